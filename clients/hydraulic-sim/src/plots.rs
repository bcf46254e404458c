//! SVG plots of a run: the paper's figure 2 (a base-frame coordinate of the tool against its
//! reference for the weighted cases) and figure 3 (a joint through the singularity, all
//! cases), and per case the joint speeds, the singular-region quantities σ̂, λ, w and the
//! joints against their ranges.
//!
//! Every figure is described as a [`Chart`] (pure data, testable) and drawn by one function,
//! in the style every ikd figure shares (`ikd-plot`).

use crate::runner::{CaseLog, Sample};
use crate::scenario::Scenario;
use crate::summary::CaseRun;
use crate::SimError;
use ikd_plot::{color, draw_legend, draw_line, legend_sample, Stroke};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone)]
struct Line {
    /// Legend entry; `None` keeps the line out of the legend.
    name: Option<String>,
    points: Vec<(f64, f64)>,
    color: RGBColor,
    stroke: Stroke,
}

/// One time plot.
#[derive(Debug, Clone)]
struct Chart {
    title: String,
    y_label: String,
    lines: Vec<Line>,
    /// Fixed y range; default: the data's, padded. Points beyond it are drawn on its edge.
    y_range: Option<(f64, f64)>,
    /// Vertical dashed lines (time, label), e.g. the moment of a breakdown.
    events: Vec<(f64, String)>,
}

fn series(log: &CaseLog, f: impl Fn(&Sample) -> f64) -> Vec<(f64, f64)> {
    thin(
        log.samples
            .iter()
            .map(|s| (s.t, f(s)))
            .filter(|p| p.1.is_finite())
            .collect(),
    )
}

/// A line of more points than two per pixel column of the figure is cut into that many runs
/// and each run drawn by its lowest and highest point, in time order: the line looks the same
/// (every peak kept) without megabytes of SVG for a minute at 1 kHz.
fn thin(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let columns = ikd_plot::WIDTH as usize;
    if points.len() <= 2 * columns {
        return points;
    }
    points
        .chunks(points.len().div_ceil(columns))
        .flat_map(|run| {
            let by_value = |a: &&(f64, f64), b: &&(f64, f64)| a.1.total_cmp(&b.1);
            let lowest = *run.iter().min_by(by_value).expect("a run has points");
            let highest = *run.iter().max_by(by_value).expect("a run has points");
            if lowest.0 <= highest.0 {
                [lowest, highest]
            } else {
                [highest, lowest]
            }
        })
        .collect()
}

/// A dashed horizontal line across the run.
fn level(duration: f64, name: Option<String>, y: f64, color: RGBColor) -> Line {
    Line {
        name,
        points: vec![(0.0, y), (duration, y)],
        color,
        stroke: Stroke::Dashed,
    }
}

/// A vertical marker at the breakdown, if the case broke down.
fn breakdown_event(run: &CaseRun) -> Option<(f64, String)> {
    let b = run.summary.breakdown.as_ref()?;
    Some((b.time, format!("{} breaks down", run.log.case.name)))
}

/// Figure 2 of the paper: the tool's base-frame coordinate against time for the chosen
/// cases, with the reference dashed.
fn position_chart(scenario: &Scenario, runs: &[CaseRun]) -> Chart {
    let axis = scenario.figures.position_axis;
    let name = ["x", "y", "z"][axis];
    let chosen: Vec<&CaseLog> = runs
        .iter()
        .map(|r| &r.log)
        .filter(|l| scenario.figures.position_cases.contains(&l.case.name))
        .collect();
    let mut lines: Vec<Line> = chosen
        .iter()
        .enumerate()
        .map(|(i, log)| Line {
            name: Some(log.case.label.clone()),
            points: series(log, |s| s.pose.position[axis]),
            color: color(i),
            stroke: Stroke::Solid,
        })
        .collect();
    if let Some(first) = chosen.first() {
        lines.push(Line {
            name: Some(format!("{name}₀ reference")),
            points: series(first, |s| s.position_reference[axis]),
            color: BLACK,
            stroke: Stroke::Dashed,
        });
    }
    Chart {
        title: format!("Figure 2: tool {name}₀ in the base frame"),
        y_label: format!("{name}₀ (m)"),
        lines,
        y_range: None,
        events: Vec::new(),
    }
}

/// Figure 3 of the paper: one joint through the singularity, every case.
fn joint_chart(scenario: &Scenario, runs: &[CaseRun]) -> Chart {
    let j = scenario.figures.joint;
    let joint = &scenario.robot.chain().variables()[j].name;
    let mut lines: Vec<Line> = runs
        .iter()
        .enumerate()
        .map(|(i, run)| Line {
            name: Some(run.log.case.label.clone()),
            points: series(&run.log, |s| s.q[j]),
            color: color(i),
            stroke: Stroke::Solid,
        })
        .collect();
    if let Some(marker) = scenario.figures.joint_marker {
        lines.push(level(
            scenario.duration(),
            Some(format!("singular {joint}")),
            marker,
            BLACK,
        ));
    }
    let events = runs.iter().filter_map(breakdown_event).collect();
    Chart {
        title: format!("Figure 3: {joint} through the singularity"),
        y_label: format!("{joint} (rad)"),
        lines,
        y_range: None,
        events,
    }
}

/// Drive speeds of every joint with their flow limits (dashed); the y range is the limits'
/// so that a runaway demand does not flatten the plot.
fn joint_speed_chart(scenario: &Scenario, run: &CaseRun) -> Chart {
    let log = &run.log;
    let variables = scenario.robot.chain().variables();
    let limits = &scenario.servo.max_speed;
    let mut lines = Vec::new();
    for (j, v) in variables.iter().enumerate() {
        lines.push(Line {
            name: Some(format!("{} speed", v.name)),
            points: series(log, |s| s.q_dot[j]),
            color: color(j),
            stroke: Stroke::Solid,
        });
        for sign in [1.0, -1.0] {
            lines.push(level(
                log.case.maneuver.duration,
                None,
                sign * limits[j],
                color(j),
            ));
        }
    }
    let top = 1.1 * limits.iter().fold(0.0f64, |a, &b| a.max(b));
    Chart {
        title: format!("{}: joint speeds (dashed: drive limits)", log.case.label),
        y_label: "q̇ (rad/s)".into(),
        lines,
        y_range: Some((-top, top)),
        events: breakdown_event(run).into_iter().collect(),
    }
}

/// Every joint that has a range, as the fraction of it, (q − lower)/(upper − lower), with
/// the bounds 0 and 1 dashed: how close the run took each joint to its limits.
fn joint_range_chart(scenario: &Scenario, log: &CaseLog) -> Chart {
    let joints = scenario.robot.solver().limits().joints();
    let duration = log.case.maneuver.duration;
    let mut lines: Vec<Line> = scenario
        .robot
        .chain()
        .variables()
        .iter()
        .zip(joints)
        .enumerate()
        .filter_map(|(j, (v, l))| {
            let (lower, upper) = l.position?;
            Some(Line {
                name: Some(v.name.clone()),
                points: series(log, |s| (s.q[j] - lower) / (upper - lower)),
                color: color(j),
                stroke: Stroke::Solid,
            })
        })
        .collect();
    lines.extend([0.0, 1.0].map(|y| level(duration, None, y, BLACK)));
    Chart {
        title: format!(
            "{}: joints in their ranges (dashed: the limits)",
            log.case.label
        ),
        y_label: "(q − lower) / (upper − lower)".into(),
        lines,
        y_range: Some((-0.05, 1.05)),
        events: Vec::new(),
    }
}

/// The singular-region quantities: σ̂ against ε, the damping λ and the variable weights.
fn region_chart(scenario: &Scenario, log: &CaseLog) -> Chart {
    let mut lines = vec![
        Line {
            name: Some("σ̂".into()),
            points: series(log, |s| s.sigma_hat),
            color: color(0),
            stroke: Stroke::Solid,
        },
        level(
            log.case.maneuver.duration,
            Some("ε".into()),
            log.case.settings.epsilon,
            color(0),
        ),
        Line {
            name: Some("λ".into()),
            points: series(log, |s| s.lambda),
            color: color(1),
            stroke: Stroke::Solid,
        },
    ];
    let components = scenario.robot.solver().task().components();
    for (r, c) in components.iter().enumerate() {
        let varies = log
            .samples
            .iter()
            .any(|s| s.weights[r] != 1.0 && s.weights[r].is_finite());
        if varies {
            lines.push(Line {
                name: Some(format!("w ({c})")),
                points: series(log, |s| s.weights[r]),
                color: color(2 + r),
                stroke: Stroke::Solid,
            });
        }
    }
    Chart {
        title: format!("{}: singular region", log.case.label),
        y_label: "σ̂, λ, w".into(),
        lines,
        y_range: Some((0.0, 1.05)),
        events: Vec::new(),
    }
}

fn data_range(chart: &Chart) -> (f64, f64) {
    let (lo, hi) = chart
        .lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
            (lo.min(y), hi.max(y))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad, hi + pad)
}

fn draw(path: &Path, chart: &Chart, duration: f64) -> Result<(), SimError> {
    let (y0, y1) = chart.y_range.unwrap_or_else(|| data_range(chart));
    ikd_plot::write_svg(path, 540, |root| {
        let mut ctx = ikd_plot::frame(root, &chart.title, 20, 64)
            .build_cartesian_2d(0.0..duration, y0..y1)?;
        ctx.configure_mesh()
            .x_desc("t (s)")
            .y_desc(chart.y_label.as_str())
            .draw()?;
        for line in &chart.lines {
            // Points beyond a fixed range are drawn on its edge.
            let points = line
                .points
                .iter()
                .map(|&(t, y)| (t, y.clamp(y0, y1)))
                .collect();
            draw_line(
                &mut ctx,
                points,
                line.color,
                line.stroke,
                line.name.as_deref(),
            )?;
        }
        for (t, label) in &chart.events {
            let style = BLACK.stroke_width(1);
            ctx.draw_series(DashedLineSeries::new(vec![(*t, y0), (*t, y1)], 4, 4, style))?
                .label(label.as_str())
                .legend(move |at| legend_sample(at, style, Stroke::Dashed));
        }
        draw_legend(&mut ctx, SeriesLabelPosition::UpperLeft)
    })
    .map_err(|e| SimError::Plot {
        path: e.path,
        message: e.message,
    })
}

/// The scenario-level figures, written into `out`; returns their file names.
pub fn write_scenario(
    scenario: &Scenario,
    runs: &[CaseRun],
    out: &Path,
) -> Result<Vec<String>, SimError> {
    let mut names = Vec::new();
    if !scenario.figures.position_cases.is_empty() {
        names.push(("fig2_position.svg", position_chart(scenario, runs)));
    }
    names.push(("fig3_joint.svg", joint_chart(scenario, runs)));
    for (name, chart) in &names {
        draw(&out.join(name), chart, scenario.duration())?;
    }
    Ok(names.into_iter().map(|(n, _)| n.to_string()).collect())
}

/// A case's own figures, written into its folder; returns their paths relative to `out`.
pub fn write_case(
    scenario: &Scenario,
    run: &CaseRun,
    case_dir: &Path,
) -> Result<Vec<PathBuf>, SimError> {
    let log = &run.log;
    let charts = [
        ("joint_speeds.svg", joint_speed_chart(scenario, run)),
        ("region.svg", region_chart(scenario, log)),
        ("joint_ranges.svg", joint_range_chart(scenario, log)),
    ];
    let mut written = Vec::new();
    for (name, chart) in &charts {
        draw(&case_dir.join(name), chart, log.case.maneuver.duration)?;
        written.push(Path::new(&log.case.name).join(name));
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::thin;

    #[test]
    fn a_long_line_is_thinned_to_its_extremes_per_column() {
        let short: Vec<(f64, f64)> = (0..100).map(|i| (i as f64, 0.0)).collect();
        assert_eq!(thin(short.clone()), short);
        // A minute at 1 kHz with one spike: two points per column, the spike kept.
        let mut long: Vec<(f64, f64)> = (0..60_000).map(|i| (i as f64 * 1e-3, 0.0)).collect();
        long[31_234].1 = 5.0;
        let thinned = thin(long);
        assert!(
            thinned.len() <= 2 * ikd_plot::WIDTH as usize,
            "{}",
            thinned.len()
        );
        assert!(thinned.contains(&(31.234, 5.0)));
        assert!(thinned.windows(2).all(|w| w[0].0 <= w[1].0), "time order");
    }
}
