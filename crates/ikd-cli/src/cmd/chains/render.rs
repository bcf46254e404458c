//! `ikd chains` reports: text (one line a chain), Markdown (the corpus document) and JSON.

use super::{Args, ChainSurvey, FileSurvey, LoadedChain};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::fmt::Write as _;

fn loaded_chains(s: &FileSurvey) -> impl Iterator<Item = (&ChainSurvey, &LoadedChain)> {
    s.outcome
        .iter()
        .flat_map(|f| &f.chains)
        .filter_map(|c| c.outcome.as_ref().ok().map(|l| (c, l)))
}

fn chain_count(s: &FileSurvey) -> usize {
    s.outcome.as_ref().map_or(0, |f| f.chains.len())
}

pub fn text(surveys: &[FileSurvey], tolerance: f64) -> String {
    let mut out = String::new();
    for s in surveys {
        match &s.outcome {
            Err(why) => {
                let _ = writeln!(out, "{}: refused: {why}", s.name);
            }
            Ok(f) => {
                let loaded = loaded_chains(s).count();
                let _ = writeln!(
                    out,
                    "{}: robot '{}', {} links, {} chains root → leaf, {loaded} loaded",
                    s.name,
                    f.robot,
                    f.links,
                    f.chains.len()
                );
                for w in &f.warnings {
                    let _ = writeln!(out, "  warning: {w}");
                }
                for c in &f.chains {
                    let _ = match &c.outcome {
                        Ok(l) => writeln!(
                            out,
                            "  {} → {}: {} joints{}, max discrepancy {:.1e}{}",
                            c.base,
                            c.tip,
                            l.joints,
                            mimic_note(l),
                            l.discrepancy,
                            if l.discrepancy <= tolerance {
                                ""
                            } else {
                                "  FAILED"
                            }
                        ),
                        Err(r) => writeln!(out, "  {} → {}: refused: {}", c.base, c.tip, r.message),
                    };
                }
            }
        }
    }
    out
}

fn mimic_note(l: &LoadedChain) -> String {
    match l.mimics {
        0 => String::new(),
        m => format!(" (+{m} mimic)"),
    }
}

pub fn json(surveys: &[FileSurvey], tolerance: f64) -> Value {
    let files: Vec<Value> = surveys
        .iter()
        .map(|s| match &s.outcome {
            Err(why) => json!({ "file": s.name, "refused": why }),
            Ok(f) => {
                let chains: Vec<Value> = f
                    .chains
                    .iter()
                    .map(|c| match &c.outcome {
                        Ok(l) => json!({
                            "base": c.base,
                            "tip": c.tip,
                            "joints": l.joints,
                            "mimics": l.mimics,
                            "discrepancy": l.discrepancy,
                            "ok": l.discrepancy <= tolerance,
                        }),
                        Err(r) => json!({
                            "base": c.base,
                            "tip": c.tip,
                            "refused": r.message,
                            "kind": r.kind,
                        }),
                    })
                    .collect();
                json!({
                    "file": s.name,
                    "robot": f.robot,
                    "links": f.links,
                    "warnings": f.warnings,
                    "chains": chains,
                })
            }
        })
        .collect();
    json!({ "tolerance": tolerance, "files": files })
}

/// The corpus document: totals, refusals by reason, one row per file. Nothing in it depends
/// on the machine or the time, so a run reproduces it byte for byte.
pub fn markdown(label: &str, surveys: &[FileSurvey], args: &Args) -> String {
    let readable = surveys.iter().filter(|s| s.outcome.is_ok()).count();
    let chains: usize = surveys.iter().map(chain_count).sum();
    let loaded: usize = surveys.iter().map(|s| loaded_chains(s).count()).sum();
    let worst = surveys
        .iter()
        .flat_map(loaded_chains)
        .map(|(_, l)| l.discrepancy)
        .fold(0.0f64, f64::max);
    let mut reasons: BTreeMap<&str, usize> = BTreeMap::new();
    for c in surveys
        .iter()
        .flat_map(|s| s.outcome.iter().flat_map(|f| &f.chains))
    {
        if let Err(r) = &c.outcome {
            *reasons.entry(r.kind).or_default() += 1;
        }
    }
    let mut out = String::new();
    let _ = writeln!(out, "# URDF chains of {label}\n");
    let _ = writeln!(
        out,
        "Every serial chain from each root link to each leaf link of every `.urdf` file, as \
         `ikd chains` loads it. A loaded chain is checked at {} random configurations within \
         its joint ranges: the Jacobian against central finite differences of the forward \
         kinematics, and the forward kinematics against a plain product of the joints' \
         transforms; the largest relative discrepancy must stay below {:.0e}.\n",
        args.configurations, args.tolerance
    );
    let _ = writeln!(
        out,
        "- files: {} ({readable} read, {} refused as a whole)",
        surveys.len(),
        surveys.len() - readable
    );
    let _ = writeln!(
        out,
        "- chains root → leaf: {chains}, loaded {loaded}, refused {}",
        chains - loaded
    );
    let _ = writeln!(
        out,
        "- largest discrepancy of a loaded chain: {worst:.1e}\n"
    );
    if !reasons.is_empty() {
        out.push_str("| chains refused because | chains |\n|---|---|\n");
        for (reason, n) in &reasons {
            let _ = writeln!(out, "| {} | {n} |", cell(reason));
        }
        out.push('\n');
    }
    out.push_str(
        "| file | robot | links | chains | loaded | most joints | refused: why (chains) |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for s in surveys {
        match &s.outcome {
            Err(why) => {
                let _ = writeln!(
                    out,
                    "| {} | – | – | – | – | – | whole file: {} |",
                    s.name,
                    cell(why)
                );
            }
            Ok(f) => {
                let most = loaded_chains(s)
                    .max_by_key(|(_, l)| l.joints)
                    .map(|(c, l)| format!("{} ({} → {})", l.joints, c.base, c.tip))
                    .unwrap_or_else(|| "–".into());
                let mut why: BTreeMap<&str, usize> = BTreeMap::new();
                for c in &f.chains {
                    if let Err(r) = &c.outcome {
                        *why.entry(r.kind).or_default() += 1;
                    }
                }
                let why: Vec<String> = why
                    .iter()
                    .map(|(k, n)| format!("{} ({n})", cell(k)))
                    .collect();
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {} | {} | {} |",
                    s.name,
                    cell(&f.robot),
                    f.links,
                    f.chains.len(),
                    loaded_chains(s).count(),
                    cell(&most),
                    why.join(", ")
                );
            }
        }
    }
    out
}

/// Text safe inside a Markdown table cell (no column breaks, no HTML tags).
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
        .replace('<', "&lt;")
        .replace('\n', " ")
}
