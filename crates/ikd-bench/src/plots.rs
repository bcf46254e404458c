//! SVG plots of a run: the round-trip distribution of every IPC mode, and the scaling curve of
//! the many-robot runs. Each figure is built as data ([`Chart`]) and drawn by one function,
//! in the style every ikd figure shares (`ikd-plot`).

use crate::ipc::IpcResult;
use crate::multi::MultiResult;
use ikd_plot::{color, draw_legend, draw_line, DrawError, Stroke, SvgArea};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use std::path::Path;

struct Line {
    name: String,
    points: Vec<(f64, f64)>,
}

/// One panel: lines over a linear x axis.
struct Chart {
    title: String,
    x_label: String,
    y_label: String,
    /// The x axis spans this range; plotters puts ticks on its integers.
    x_range: (f64, f64),
    /// The label of an x tick.
    x_format: fn(&f64) -> String,
    /// A logarithmic y axis, for latencies (they span decades); linear otherwise.
    log_y: bool,
    /// Where the legend covers the least of the lines.
    legend: SeriesLabelPosition,
    lines: Vec<Line>,
}

/// Where a percentile sits on the distribution's x axis: −log10(1 − p), so 90, 99, 99.9 …
/// are evenly spaced and the tail gets the room it deserves.
fn percentile_x(p: f64) -> f64 {
    -(1.0 - (p / 100.0).min(0.99999)).log10()
}

fn percentile_label(x: &f64) -> String {
    let p = 100.0 * (1.0 - 10f64.powf(-x));
    format!("p{}", (p * 1e3).round() / 1e3)
}

/// Instance counts are powers of two apart: x is log2(instances).
fn instances_label(x: &f64) -> String {
    format!("{}", 2f64.powf(*x).round())
}

/// The distinct placements of `labels`, in order of appearance.
fn placements<'a>(labels: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for l in labels {
        if !out.contains(&l) {
            out.push(l);
        }
    }
    out
}

/// One panel per placement: the round-trip percentile curve of every wait mode and pacing.
fn latency_charts(ipc: &[IpcResult]) -> Vec<Chart> {
    placements(ipc.iter().map(|r| r.placement.as_str()))
        .into_iter()
        .map(|placement| Chart {
            title: format!("IPC round trip, client process → ikd serve → client ({placement})"),
            x_label: "percentile".into(),
            y_label: "round trip (µs)".into(),
            x_range: (0.0, 5.0),
            x_format: percentile_label,
            log_y: true,
            // Percentile curves rise to the right: the lower right is empty.
            legend: SeriesLabelPosition::LowerRight,
            lines: ipc
                .iter()
                .filter(|r| r.placement == placement)
                .map(|r| Line {
                    name: format!("{}, {}", r.wait, r.pacing),
                    points: r
                        .curve
                        .iter()
                        .map(|[p, ns]| (percentile_x(*p), ns / 1e3))
                        .collect(),
                })
                .collect(),
        })
        .collect()
}

/// Round-trip p50/p99 at the control rate, and flat-out throughput, against the instance
/// count, one line per placement.
fn scaling_charts(multi: &[MultiResult]) -> [Chart; 2] {
    let x = |m: &MultiResult| (m.instances as f64).log2();
    let x_range = (0.0, multi.iter().map(x).fold(1.0, f64::max));
    let rate = multi.first().map_or(0.0, |m| m.rate_hz);
    let groups = placements(multi.iter().map(|m| m.placement.as_str()));
    let line = |placement: &str, name: &str, y: fn(&MultiResult) -> f64| Line {
        name: format!("{name}, {placement}"),
        points: multi
            .iter()
            .filter(|m| m.placement == placement)
            .map(|m| (x(m), y(m)))
            .collect(),
    };
    let latency = Chart {
        title: format!("Round trip with every instance at {rate} Hz"),
        x_label: "instances (one server)".into(),
        y_label: "round trip (µs)".into(),
        x_range,
        x_format: instances_label,
        log_y: true,
        legend: SeriesLabelPosition::UpperLeft,
        lines: groups
            .iter()
            .flat_map(|p| {
                [
                    line(p, "p50", |m| m.p50_ns as f64 / 1e3),
                    line(p, "p99", |m| m.p99_ns as f64 / 1e3),
                ]
            })
            .collect(),
    };
    let throughput = Chart {
        title: "Flat-out throughput (all instances, back to back)".into(),
        x_label: "instances (one server)".into(),
        y_label: "steps / s".into(),
        x_range,
        x_format: instances_label,
        log_y: false,
        legend: SeriesLabelPosition::UpperRight,
        lines: groups
            .iter()
            .map(|p| line(p, "steps/s", |m| m.flat_out_steps_per_s))
            .collect(),
    };
    [latency, throughput]
}

/// The span of `values`, or (1, 10) when there are none.
fn range(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let lo = values.clone().fold(f64::INFINITY, f64::min);
    let hi = values.fold(f64::NEG_INFINITY, f64::max);
    if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (1.0, 10.0)
    }
}

fn draw_chart(area: &SvgArea<'_>, chart: &Chart) -> Result<(), DrawError> {
    let (y0, y1) = range(
        chart
            .lines
            .iter()
            .flat_map(|l| l.points.iter())
            .map(|p| p.1)
            .filter(|y| *y > 0.0),
    );
    if chart.log_y {
        draw_on(area, chart, (y0 * 0.8..y1 * 1.25).log_scale())
    } else {
        draw_on(area, chart, 0.0..y1 * 1.1)
    }
}

/// Draws `chart` with the y coordinate `y` (linear or logarithmic).
fn draw_on<Y>(area: &SvgArea<'_>, chart: &Chart, y: Y) -> Result<(), DrawError>
where
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let (x0, x1) = chart.x_range;
    let pad = (x1 - x0).max(1e-9) * 0.04;
    let mut ctx =
        ikd_plot::frame(area, &chart.title, 18, 70).build_cartesian_2d(x0 - pad..x1 + pad, y)?;
    ctx.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .x_labels((x1 - x0).round() as usize + 1)
        .x_label_formatter(&chart.x_format)
        .y_labels(12)
        .y_label_formatter(&|v: &f64| format!("{v:.0}"))
        // The minor grid of a log axis crowds into a grey band near each power of ten.
        .light_line_style(TRANSPARENT)
        .draw()?;
    for (i, line) in chart.lines.iter().enumerate() {
        let points = line.points.clone();
        draw_line(&mut ctx, points, color(i), Stroke::Solid, Some(&line.name))?;
        // Each measurement is marked: the lines join only a few levels.
        ctx.draw_series(
            line.points
                .iter()
                .map(|&p| Circle::new(p, 3, color(i).filled())),
        )?;
    }
    draw_legend(&mut ctx, chart.legend.clone())
}

/// Draws `charts` stacked in one SVG file.
fn draw(path: &Path, charts: &[Chart]) -> anyhow::Result<()> {
    ikd_plot::write_svg(path, 480 * charts.len() as u32, |root| {
        for (area, chart) in root.split_evenly((charts.len(), 1)).iter().zip(charts) {
            draw_chart(area, chart)?;
        }
        Ok(())
    })?;
    Ok(())
}

/// `latency.svg` (when there are IPC results) and `scaling.svg` (many-robot results) in
/// `dir`; returns the files written.
pub fn write(
    dir: &Path,
    ipc: &[IpcResult],
    multi: &[MultiResult],
) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let mut files = Vec::new();
    if !ipc.is_empty() {
        let path = dir.join("latency.svg");
        draw(&path, &latency_charts(ipc))?;
        files.push(path);
    }
    if !multi.is_empty() {
        let path = dir.join("scaling.svg");
        draw(&path, &scaling_charts(multi))?;
        files.push(path);
    }
    Ok(files)
}
