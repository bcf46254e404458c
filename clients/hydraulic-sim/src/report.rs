//! The human-readable results: a plain-text table of the cases (what `ikd sim` and `ikd demo`
//! print) and `report.md`, which tabulates the cases and embeds the plots.

use crate::scenario::{PublishedValue, Scenario};
use crate::summary::{Comparison, Summary};
use std::fmt::Write;

fn header(scenario: &Scenario) -> Vec<String> {
    let mut h = vec!["case".to_string(), "max y₀ err (m)".to_string()];
    h.extend(
        scenario
            .robot
            .solver()
            .task()
            .components()
            .iter()
            .map(|c| format!("err {c}")),
    );
    h.extend(
        [
            "peak q̇ (rad/s)",
            "max demand/limit",
            "max Δ(δq/δt)",
            "limit hits",
            "broke down",
        ]
        .map(String::from),
    );
    h
}

/// One row of the case table: the figures the paper compares.
fn row(scenario: &Scenario, s: &Summary) -> Vec<String> {
    let mut cells = vec![s.case.clone(), format!("{:.4}", s.max_y0_error)];
    for c in scenario.robot.solver().task().components() {
        let value = s
            .max_abs_task_error
            .get(&c.to_string())
            .copied()
            .unwrap_or(f64::NAN);
        cells.push(format!("{value:.4}"));
    }
    cells.push(format!("{:.3}", s.max_joint_speed));
    cells.push(format_ratio(s.max_demand_ratio));
    cells.push(format!("{:.4}", s.max_step_rate_jump));
    cells.push(s.limit_hits.to_string());
    cells.push(match &s.breakdown {
        Some(b) => format!("yes, t = {:.2} s", b.time),
        None => "no".into(),
    });
    cells
}

/// A ratio that may be astronomically large (a pseudo-inverse at a singularity).
fn format_ratio(r: f64) -> String {
    if r >= 1000.0 {
        format!("{r:.2e}")
    } else {
        format!("{r:.3}")
    }
}

const PAPER_HEADER: [&str; 5] = ["quantity", "case", "paper", "ikd", "difference"];

/// One row of the paper-vs-ikd table.
fn paper_row(case: &str, c: &Comparison) -> Vec<String> {
    let paper = match &c.paper {
        PublishedValue::Number(v) => v.to_string(),
        PublishedValue::Words(w) => w.clone(),
    };
    let difference = c
        .relative_difference
        .map_or_else(|| "—".to_string(), |d| format!("{:+.1} %", 100.0 * d));
    vec![
        c.quantity.clone(),
        case.to_string(),
        paper,
        c.ikd_text.clone(),
        difference,
    ]
}

fn paper_rows(summaries: &[Summary]) -> Vec<Vec<String>> {
    summaries
        .iter()
        .flat_map(|s| s.paper.iter().map(|c| paper_row(&s.case, c)))
        .collect()
}

/// The published figures beside the run's as aligned plain text (empty when the scenario
/// gives none).
pub fn paper_text_table(summaries: &[Summary]) -> String {
    headed_text(&PAPER_HEADER, paper_rows(summaries))
}

/// `rows` under `head` as aligned plain text; empty without rows.
fn headed_text(head: &[&str], rows: Vec<Vec<String>>) -> String {
    if rows.is_empty() {
        return String::new();
    }
    let head = head.iter().map(|h| h.to_string()).collect();
    aligned(&[vec![head], rows].concat())
}

/// `rows` under `head` as a markdown table.
fn headed_markdown(head: &[&str], rows: &[Vec<String>]) -> String {
    let mut md = format!("| {} |\n|{}\n", head.join(" | "), "---|".repeat(head.len()));
    for r in rows {
        let _ = writeln!(md, "| {} |", r.join(" | "));
    }
    md
}

/// The case table as aligned plain text.
pub fn text_table(scenario: &Scenario, summaries: &[Summary]) -> String {
    let mut rows = vec![header(scenario)];
    rows.extend(summaries.iter().map(|s| row(scenario, s)));
    aligned(&rows)
}

/// Rows of cells as left-aligned columns.
fn aligned(rows: &[Vec<String>]) -> String {
    let columns = rows[0].len();
    let widths: Vec<usize> = (0..columns)
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    let mut text = String::new();
    for r in rows {
        let line: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(cell, w)| format!("{cell:<w$}", w = *w))
            .collect();
        let _ = writeln!(text, "{}", line.join("  ").trim_end());
    }
    text
}

fn markdown_table(scenario: &Scenario, summaries: &[Summary]) -> String {
    let head = header(scenario);
    let head: Vec<&str> = head.iter().map(String::as_str).collect();
    let rows: Vec<Vec<String>> = summaries.iter().map(|s| row(scenario, s)).collect();
    headed_markdown(&head, &rows)
}

/// `## Paper vs ikd`: the published figures beside the run's, and what α is.
fn paper_section(scenario: &Scenario, summaries: &[Summary]) -> String {
    let rows = paper_rows(summaries);
    if rows.is_empty() {
        return String::new();
    }
    let mut md = format!(
        "## Paper vs ikd\n\n{}\n",
        headed_markdown(&PAPER_HEADER, &rows)
    );
    if let Some(row) = scenario.coupling_row {
        let component = &scenario.robot.solver().task().components()[row];
        let _ = writeln!(
            md,
            "α is |ũₘ| on `{component}`: ũₘ is the unit output singular vector of the smallest \
             singular value of the weighted Jacobian W J the solver used (as the step reports \
             it), taken at the step with the smallest σ̂, i.e. where the arm came closest to the \
             singularity; W there is given, and so is α of J \
             alone (W = I) at the same configuration. At the singularity ũₘ ∝ W⁻¹u₀, u₀ being \
             J's own degenerate direction, so the weighting alone maps α of J to α of W J. \
             *Difference* is (ikd − paper) / paper; the paper's figures are as published.\n"
        );
    }
    md
}

const LIMITS_HEADER: [&str; 7] = [
    "case",
    "clipped steps",
    "closest to a limit",
    "rms task err",
    "max task err",
    "clipped vs baseline",
    "rms err / baseline",
];

/// The joint-limit table, one row per case, set against the scenario's `baseline` case
/// (no rows when the scenario names none).
fn limits_rows(scenario: &Scenario, summaries: &[Summary]) -> Vec<Vec<String>> {
    let Some(base) = scenario
        .baseline
        .as_ref()
        .and_then(|b| summaries.iter().find(|s| &s.case == b))
    else {
        return Vec::new();
    };
    summaries
        .iter()
        .map(|s| {
            let closest = s.min_limit_margin.as_ref().map_or_else(
                || "—".to_string(),
                |m| {
                    format!(
                        "{:.2} % of {}'s range at t = {:.2} s",
                        100.0 * m.margin,
                        m.joint,
                        m.t
                    )
                },
            );
            vec![
                s.case.clone(),
                s.clipped_steps.to_string(),
                closest,
                format!("{:.3e}", s.rms_task_error),
                format!("{:.3e}", s.max_task_error),
                format!("{} vs {}", s.clipped_steps, base.clipped_steps),
                format!("{:.3}", s.rms_task_error / base.rms_task_error),
            ]
        })
        .collect()
}

/// The joint-limit comparison as aligned plain text (empty when the scenario names no
/// baseline).
pub fn limits_text_table(scenario: &Scenario, summaries: &[Summary]) -> String {
    headed_text(&LIMITS_HEADER, limits_rows(scenario, summaries))
}

/// `## Joint limits`: every case's limit hits and task error against the baseline's.
fn limits_section(scenario: &Scenario, summaries: &[Summary]) -> String {
    let rows = limits_rows(scenario, summaries);
    let Some(baseline) = scenario.baseline.as_ref().filter(|_| !rows.is_empty()) else {
        return String::new();
    };
    format!(
        "## Joint limits\n\n{}\nClipped steps are the IK's limit hits: periods whose δq the \
         solver clipped to keep a joint in range (*limit hits* above count the drives' end-stop \
         contacts). The task error is |∫(ẋ − J q̇) dt| over all components (m and rad \
         together, as the step's least squares weighs them with W = I), its RMS and maximum \
         over the run; the last two columns set each case against `{baseline}`.\n\n",
        headed_markdown(&LIMITS_HEADER, &rows)
    )
}

/// Where the figures of a run are, relative to the output folder.
pub struct FigureFiles<'a> {
    pub scenario: &'a [String],
    /// Per case, in case order.
    pub cases: &'a [Vec<std::path::PathBuf>],
}

/// `report.md`: the setting, the case table and every plot. `source` says where the steps
/// came from (the service instance, or in-process).
pub fn markdown(
    scenario: &Scenario,
    summaries: &[Summary],
    figures: &FigureFiles<'_>,
    source: &str,
) -> String {
    let robot = &scenario.robot;
    let servo = &scenario.servo;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Scenario `{}`\n\n{}\n",
        scenario.name, scenario.description
    );
    let _ = writeln!(
        md,
        "- Robot: `{}` — {}\n- Task: {}\n- Control: {} Hz ({:.0} ms period), {:.1} s simulated (longest case); steps from {source}\n\
         - Drives: proportional servos, bandwidth {} rad/s, integrated at {} Hz; speed limits {:?}; \
         valve lag {} s; dead band {} rad\n",
        robot.name(),
        robot.description(),
        robot
            .solver()
            .task()
            .components()
            .iter()
            .map(|c| format!("`{c}`"))
            .collect::<Vec<_>>()
            .join(", "),
        robot.rate_hz(),
        scenario.dt * 1000.0,
        scenario.duration(),
        servo.bandwidth,
        servo.internal_rate_hz,
        servo.max_speed,
        servo.valve_time_constant,
        servo.dead_band,
    );
    md.push_str("## Cases\n\n");
    for s in summaries {
        let _ = writeln!(md, "- **{}** — {}: {}", s.case, s.label, s.solution);
    }
    md.push('\n');
    md.push_str(&markdown_table(scenario, summaries));
    md.push_str(
        "\nErrors are the largest accumulated task errors ∫(ẋ − J q̇) dt per component (m or rad); \
         y₀ error is the tool's base-frame y against its reference. *Demand/limit* compares the joint \
         speed the IK asked for, before the solver's own speed scaling (δq / (velocity_scale · δt)), \
         with the drive's flow limit: above 1 the drive cannot follow and the arm breaks down. \
         *Δ(δq/δt)* is the largest change of the step's joint rate between two periods (continuity).\n\n",
    );
    for (s, b) in summaries
        .iter()
        .filter_map(|s| Some((s, s.breakdown.as_ref()?)))
    {
        let _ = writeln!(
            md,
            "- `{}` broke down at t = {:.2} s (σ̂ = {:.4}): {}",
            s.case, b.time, b.sigma_hat, b.reason
        );
    }
    md.push('\n');
    md.push_str(&paper_section(scenario, summaries));
    md.push_str(&limits_section(scenario, summaries));
    md.push_str("## Figures\n\n");
    for f in figures.scenario {
        let _ = writeln!(md, "![{f}]({f})\n");
    }
    for (s, files) in summaries.iter().zip(figures.cases) {
        let _ = writeln!(md, "### {}\n", s.label);
        for f in files {
            let _ = writeln!(md, "![{}]({})\n", f.display(), f.display());
        }
        let _ = writeln!(
            md,
            "Data: [`{0}/timeseries.csv`]({0}/timeseries.csv), [`{0}/summary.json`]({0}/summary.json)\n",
            s.case
        );
    }
    md
}
