//! The look every ikd figure shares — the simulator's run plots (`ikd sim`, `ikd demo`) and
//! the benchmark's latency and scaling plots (`ikd bench`) — so that they read as one set:
//! one palette, one line width, one legend box and sample, one frame, one way of writing an
//! SVG file. What a figure shows (its data, axes and labels) stays with its crate.

use plotters::coord::Shift;
use plotters::element::IntoDynElement;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Line colours, in the order lines take them: eight of matplotlib's "tab10" colours, so
/// that neighbouring lines are easy to tell apart.
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// The `i`-th line's colour (the palette repeats beyond its length).
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Width of every figure in pixels (one chart is this wide; a figure grows downwards).
pub const WIDTH: u32 = 960;

/// The style of a data line: its colour, 2 px wide.
fn line_style(color: RGBColor) -> ShapeStyle {
    color.stroke_width(2)
}

/// How a line is drawn: data solid, references and limits dashed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    Solid,
    Dashed,
}

/// The legend's sample of a line, 18 px long: two strokes, joined for a solid line and with
/// a gap between them for a dashed one (a dash pattern would not show in so short a sample).
pub fn legend_sample<'a, DB: DrawingBackend + 'a>(
    at: (i32, i32),
    style: ShapeStyle,
    stroke: Stroke,
) -> impl IntoDynElement<'a, DB, (i32, i32)> {
    let (a, b) = match stroke {
        Stroke::Solid => (9, 9),
        Stroke::Dashed => (7, 11),
    };
    EmptyElement::at(at)
        + PathElement::new(vec![(0, 0), (a, 0)], style)
        + PathElement::new(vec![(b, 0), (18, 0)], style)
}

/// Draws `points` as one line in `color`, solid or dashed, and enters it in the legend as
/// `label` (no entry when `None`).
pub fn draw_line<'a, DB, X, Y>(
    ctx: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    points: Vec<(f64, f64)>,
    color: RGBColor,
    stroke: Stroke,
    label: Option<&str>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let style = line_style(color);
    let drawn = match stroke {
        Stroke::Solid => ctx.draw_series(LineSeries::new(points, style))?,
        Stroke::Dashed => ctx.draw_series(DashedLineSeries::new(points, 8, 5, style))?,
    };
    if let Some(label) = label {
        drawn
            .label(label)
            .legend(move |at| legend_sample(at, style, stroke));
    }
    Ok(())
}

/// The legend box at `position`: white, a little transparent so that no line vanishes
/// behind it, with a black border.
pub fn draw_legend<'a, DB, X, Y>(
    ctx: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    position: SeriesLabelPosition,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    X: Ranged,
    Y: Ranged,
{
    ctx.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(position)
        .draw()
}

/// A chart's frame on `area`: the title in `title_px` sans-serif above, a 12 px margin, 40 px
/// for the x labels and `y_label_px` for the y labels (wide enough for the longest tick).
pub fn frame<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    title_px: u32,
    y_label_px: u32,
) -> ChartBuilder<'a, 'b, DB> {
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(title, ("sans-serif", title_px))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(y_label_px);
    builder
}

/// The drawing area of an SVG file being written.
pub type SvgArea<'a> = DrawingArea<SVGBackend<'a>, Shift>;
/// What drawing on an [`SvgArea`] can fail with.
pub type DrawError = DrawingAreaErrorKind<std::io::Error>;

/// A figure that could not be drawn or written.
#[derive(Debug)]
pub struct PlotError {
    pub path: PathBuf,
    pub message: String,
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "plotting {}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for PlotError {}

/// Writes the SVG file `path`, [`WIDTH`] × `height` px on white, with what `draw` puts on it.
pub fn write_svg(
    path: &Path,
    height: u32,
    draw: impl FnOnce(&SvgArea<'_>) -> Result<(), DrawError>,
) -> Result<(), PlotError> {
    let fail = |e: DrawError| PlotError {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let root = SVGBackend::new(path, (WIDTH, height)).into_drawing_area();
    root.fill(&WHITE).map_err(fail)?;
    draw(&root).map_err(fail)?;
    root.present().map_err(fail)
}
