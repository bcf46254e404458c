//! `ikd chains`: every serial chain of one or more URDF files, from each root link to each
//! leaf, loaded and checked (Jacobian against finite differences, forward kinematics against
//! a plain product of transforms), or refused with the reason. For a user's own description
//! before they serve it, and for the public corpus in `docs/robots-corpus.md`.

mod render;

use crate::Global;
use anyhow::{bail, Context};
use ikd_model::check::{check_at, configuration_in_range};
use ikd_model::{ChainSpec, ModelError, Urdf};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// Seed of the configurations each chain is checked at.
const SEED: u64 = 1;

#[derive(clap::Args)]
pub struct Args {
    /// URDF files, or folders searched for `*.urdf` files (recursively, in name order).
    #[arg(required = true)]
    paths: Vec<PathBuf>,
    /// Random configurations within the joint ranges at which each chain is checked.
    #[arg(long, default_value_t = 3)]
    configurations: usize,
    /// Largest relative discrepancy a loaded chain may show.
    #[arg(long, default_value_t = 1e-6, allow_negative_numbers = true)]
    tolerance: f64,
    /// Print a Markdown report (file names relative to the folder given).
    #[arg(long, conflicts_with = "json")]
    markdown: bool,
}

/// One file's chains.
pub struct FileSurvey {
    /// The path as given, or relative to the folder given.
    pub name: String,
    /// The `<robot name>`, or the reason the file was refused as a whole.
    pub outcome: Result<LoadedFile, String>,
}

pub struct LoadedFile {
    pub robot: String,
    pub links: usize,
    pub warnings: Vec<String>,
    pub chains: Vec<ChainSurvey>,
}

pub struct ChainSurvey {
    pub base: String,
    pub tip: String,
    pub outcome: Result<LoadedChain, Refusal>,
}

pub struct LoadedChain {
    pub joints: usize,
    pub mimics: usize,
    /// The largest discrepancy over the configurations checked.
    pub discrepancy: f64,
}

pub struct Refusal {
    /// The error's kind, stable for tables ([`ModelError::kind`]).
    pub kind: &'static str,
    pub message: String,
}

pub fn run(args: Args, global: &Global) -> anyhow::Result<()> {
    if args.tolerance.is_nan() || args.tolerance <= 0.0 {
        bail!("--tolerance must be > 0, not {}", args.tolerance);
    }
    let mut surveys = Vec::new();
    let mut label = String::new();
    for path in &args.paths {
        let files = urdf_files(path)?;
        if files.is_empty() {
            bail!("{}: no .urdf file there", path.display());
        }
        if label.is_empty() {
            label = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| path.display().to_string());
        }
        for file in files {
            let name = if path.is_dir() {
                file.strip_prefix(path)
                    .unwrap_or(&file)
                    .display()
                    .to_string()
            } else {
                file.display().to_string()
            };
            surveys.push(survey_file(&file, name, args.configurations));
        }
    }
    if global.json {
        outln!("{}", render::json(&surveys, args.tolerance))?;
    } else if args.markdown {
        out!("{}", render::markdown(&label, &surveys, &args))?;
    } else {
        out!("{}", render::text(&surveys, args.tolerance))?;
    }
    let failed = surveys
        .iter()
        .flat_map(|s| s.outcome.iter().flat_map(|f| &f.chains))
        .filter(|c| matches!(&c.outcome, Ok(l) if l.discrepancy.is_nan() || l.discrepancy > args.tolerance))
        .count();
    if failed > 0 {
        bail!(
            "{failed} loaded chains differ from the finite-difference or reference kinematics by more than {}",
            args.tolerance
        );
    }
    Ok(())
}

/// `path` itself if it is a file, else every `*.urdf` below it in name order.
fn urdf_files(path: &Path) -> anyhow::Result<Vec<PathBuf>> {
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut files = Vec::new();
    let mut folders = vec![path.to_path_buf()];
    while let Some(folder) = folders.pop() {
        let entries =
            std::fs::read_dir(&folder).with_context(|| format!("reading {}", folder.display()))?;
        for entry in entries {
            let entry = entry.with_context(|| format!("reading {}", folder.display()))?;
            let kind = entry.file_type()?;
            let p = entry.path();
            if kind.is_dir() {
                folders.push(p);
            } else if p.extension().is_some_and(|e| e == "urdf") {
                files.push(p);
            }
        }
    }
    files.sort();
    Ok(files)
}

fn survey_file(path: &Path, name: String, configurations: usize) -> FileSurvey {
    let urdf = match Urdf::read(path) {
        Ok(urdf) => urdf,
        Err(e) => {
            return FileSurvey {
                name,
                outcome: Err(e.to_string()),
            }
        }
    };
    let mut chains = Vec::new();
    for root in urdf.roots() {
        let leaves = urdf.leaves_below(root).unwrap_or_default();
        for tip in leaves.into_iter().filter(|&l| l != root) {
            chains.push(survey_chain(&urdf, root, tip, configurations));
        }
    }
    FileSurvey {
        name,
        outcome: Ok(LoadedFile {
            robot: urdf.robot_name().to_string(),
            links: urdf.links(),
            warnings: urdf.warnings().to_vec(),
            chains,
        }),
    }
}

fn survey_chain(urdf: &Urdf, base: &str, tip: &str, configurations: usize) -> ChainSurvey {
    let spec = ChainSpec {
        base: Some(base.to_string()),
        tip: Some(tip.to_string()),
    };
    let outcome = urdf.chain(&spec).map_err(refusal).map(|chain| {
        // The same configurations for the same chain on every run: reports are comparable.
        let mut rng = ChaCha8Rng::seed_from_u64(SEED);
        let discrepancy = (0..configurations)
            .map(|_| {
                let u: Vec<f64> = (0..chain.dof()).map(|_| rng.random()).collect();
                check_at(&chain, &configuration_in_range(&chain, &u)).worst()
            })
            // A NaN is kept (it fails the tolerance), not dropped as f64::max would.
            .fold(0.0, |worst: f64, d| {
                if worst >= d || worst.is_nan() {
                    worst
                } else {
                    d
                }
            });
        LoadedChain {
            joints: chain.dof(),
            mimics: chain.mimics().count(),
            discrepancy,
        }
    });
    ChainSurvey {
        base: base.to_string(),
        tip: tip.to_string(),
        outcome,
    }
}

fn refusal(e: ModelError) -> Refusal {
    Refusal {
        kind: e.kind(),
        message: e.to_string(),
    }
}
