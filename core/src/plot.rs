//! SVG line charts for trajectories and convergence studies.
//!
//! A [`Chart`] is one pair of axes (each [`Axis::Linear`] or [`Axis::Log`])
//! with a title, axis labels and named [`Series`]; [`render_svg`] lays several
//! charts out in a grid and returns the SVG text, [`write_svg`] writes it to a
//! file. Every series gets its own colour and a legend entry; a series with at
//! most 12 points is drawn with markers joined by a thin line (convergence
//! studies), a longer one as a plain line (trajectories). Points that cannot be
//! drawn are skipped, and the line is broken there: NaN or infinite values,
//! and non-positive values on a log axis.
//!
//! Rendering uses plotters' SVG backend without its `ttf` feature. In that
//! configuration plotters emits text as SVG `<text>` elements (the viewer picks
//! the font from the generic family `sans-serif`) and lays it out with a crude
//! width estimate, so no font files and no font crates are needed. A log axis
//! is drawn as a linear axis in `log10` of the data, with ticks chosen here
//! (whole decades, thinned when there are many), so any number of decades
//! works.
//!
//! Not here: bitmaps, interactive or 3-D plots, per-series styling, and the
//! data themselves (solvers and validation code produce them).

use std::path::{Path, PathBuf};

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// One named curve: `y[i]` against `x[i]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend entry; an empty name gets no legend entry.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates, as many as `x`.
    pub y: Vec<f64>,
}

/// Scale of one axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Axis {
    /// Linear scale.
    #[default]
    Linear,
    /// Base-10 logarithmic scale; non-positive values are skipped.
    Log,
}

/// One chart: a title, axis labels and scales, and its series.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Chart {
    /// Caption above the plot.
    pub title: String,
    /// Label of the horizontal axis.
    pub x_label: String,
    /// Label of the vertical axis.
    pub y_label: String,
    /// Scale of the horizontal axis.
    pub x_axis: Axis,
    /// Scale of the vertical axis.
    pub y_axis: Axis,
    /// The curves, drawn in order.
    pub series: Vec<Series>,
}

/// Why a set of charts could not be rendered or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Writing the SVG file failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file that could not be written.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A chart has no point that can be drawn on its axes.
    #[error(
        "chart {chart:?} has no finite point to draw (on a log axis only positive values count)"
    )]
    Empty {
        /// Title of the chart.
        chart: String,
    },
    /// A series has different numbers of abscissae and ordinates.
    #[error("series {series:?} of chart {chart:?} has {x} x values but {y} y values")]
    Length {
        /// Title of the chart.
        chart: String,
        /// Name of the series.
        series: String,
        /// Number of x values.
        x: usize,
        /// Number of y values.
        y: usize,
    },
    /// The grid is unusable: no charts, no columns or a zero size.
    #[error("bad layout: {0}")]
    Layout(String),
    /// plotters reported an error while drawing.
    #[error("drawing failed: {0}")]
    Draw(String),
}

/// Series with at most this many points get markers.
const MARKER_MAX_POINTS: usize = 12;

/// Tableau 10: distinct colours that stay distinct in grey-ish print.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Width of one column and height of one row used by [`write_svg`], pixels.
const DEFAULT_CELL: (u32, u32) = (560, 400);

/// Renders `charts` in a grid of `columns` columns into an SVG string.
///
/// The picture is `width` pixels wide and `height_per_row` pixels high per
/// row of the grid; charts fill the grid row by row (more columns than
/// charts are not drawn).
pub fn render_svg(
    charts: &[Chart],
    columns: usize,
    width: u32,
    height_per_row: u32,
) -> Result<String, PlotError> {
    if charts.is_empty() {
        return Err(PlotError::Layout("no charts to render".into()));
    }
    if columns == 0 || width == 0 || height_per_row == 0 {
        return Err(PlotError::Layout(format!(
            "columns = {columns}, width = {width}, height per row = {height_per_row} must all be positive"
        )));
    }
    // Check every chart before drawing anything, so errors do not depend on order.
    let prepared = charts.iter().map(prepare).collect::<Result<Vec<_>, _>>()?;
    let columns = columns.min(charts.len());
    let rows = charts.len().div_ceil(columns);
    let height = u32::try_from(rows)
        .ok()
        .and_then(|r| r.checked_mul(height_per_row))
        .ok_or_else(|| PlotError::Layout(format!("{rows} rows are too many")))?;

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let cells = root.split_evenly((rows, columns));
        for ((chart, prep), cell) in charts.iter().zip(&prepared).zip(&cells) {
            draw_chart(cell, chart, prep)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(svg)
}

/// Writes it to `path`: [`render_svg`] with 560 × 400 pixels per chart.
pub fn write_svg(path: &Path, charts: &[Chart], columns: usize) -> Result<(), PlotError> {
    let cols = columns.clamp(1, charts.len().max(1));
    let width = u32::try_from(cols)
        .ok()
        .and_then(|c| c.checked_mul(DEFAULT_CELL.0))
        .ok_or_else(|| PlotError::Layout(format!("{columns} columns are too many")))?;
    let svg = render_svg(charts, columns, width, DEFAULT_CELL.1)?;
    std::fs::write(path, svg).map_err(|source| PlotError::Io {
        path: path.to_owned(),
        source,
    })
}

fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// A series in plot coordinates (log axes already in `log10`), split at skipped points.
struct Curve {
    name: String,
    colour: RGBColor,
    segments: Vec<Vec<(f64, f64)>>,
    markers: bool,
}

/// A chart in plot coordinates: its curves, ranges and ticks.
struct Prepared {
    curves: Vec<Curve>,
    x: AxisLayout,
    y: AxisLayout,
}

/// Range and ticks of one axis, in plot coordinates.
struct AxisLayout {
    range: (f64, f64),
    ticks: Vec<f64>,
    /// Tick spacing for linear labels (data units), or `None` for decade labels.
    step: Option<f64>,
    axis: Axis,
}

/// Maps a data value to plot coordinates, or `None` if it cannot be drawn.
fn to_plot(v: f64, axis: Axis) -> Option<f64> {
    match axis {
        _ if !v.is_finite() => None,
        Axis::Linear => Some(v),
        Axis::Log => (v > 0.0).then(|| v.log10()),
    }
}

fn prepare(chart: &Chart) -> Result<Prepared, PlotError> {
    let mut curves = Vec::with_capacity(chart.series.len());
    let (mut xr, mut yr) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    for (i, s) in chart.series.iter().enumerate() {
        if s.x.len() != s.y.len() {
            return Err(PlotError::Length {
                chart: chart.title.clone(),
                series: s.name.clone(),
                x: s.x.len(),
                y: s.y.len(),
            });
        }
        let mut segments: Vec<Vec<(f64, f64)>> = vec![];
        let mut current = vec![];
        for (&x, &y) in s.x.iter().zip(&s.y) {
            match (to_plot(x, chart.x_axis), to_plot(y, chart.y_axis)) {
                (Some(px), Some(py)) => {
                    xr = (xr.0.min(px), xr.1.max(px));
                    yr = (yr.0.min(py), yr.1.max(py));
                    current.push((px, py));
                }
                _ => {
                    if !current.is_empty() {
                        segments.push(std::mem::take(&mut current));
                    }
                }
            }
        }
        if !current.is_empty() {
            segments.push(current);
        }
        let points: usize = segments.iter().map(Vec::len).sum();
        curves.push(Curve {
            name: s.name.clone(),
            colour: PALETTE[i % PALETTE.len()],
            segments,
            markers: points <= MARKER_MAX_POINTS,
        });
    }
    if xr.0 > xr.1 {
        return Err(PlotError::Empty {
            chart: chart.title.clone(),
        });
    }
    Ok(Prepared {
        curves,
        x: layout(xr, chart.x_axis),
        y: layout(yr, chart.y_axis),
    })
}

/// Pads the data range `(lo, hi)` (plot coordinates) and chooses ticks.
fn layout((lo, hi): (f64, f64), axis: Axis) -> AxisLayout {
    let span = hi - lo;
    let magnitude = lo.abs().max(hi.abs());
    let (lo, hi) = if span <= magnitude * 1e-12 || span == 0.0 {
        // A single value: a decade either side on a log axis, ±5 % (or ±1) on a linear one.
        let pad = match axis {
            Axis::Log => 0.5,
            Axis::Linear if magnitude > 0.0 => 0.05 * magnitude,
            Axis::Linear => 1.0,
        };
        (lo - pad, hi + pad)
    } else {
        (lo - 0.04 * span, hi + 0.04 * span)
    };
    match axis {
        Axis::Linear => {
            let step = nice_step(hi - lo);
            AxisLayout {
                range: (lo, hi),
                ticks: ticks(lo, hi, step),
                step: Some(step),
                axis,
            }
        }
        Axis::Log => {
            let first = lo.ceil();
            let decades = (hi.floor() - first) as i64 + 1;
            if decades >= 2 {
                // Whole decades, at most about 8 of them labelled.
                let every = ((decades as f64) / 8.0).ceil().max(1.0);
                let first = (first / every).ceil() * every;
                let mut ticks = ticks(first, hi, every);
                if decades <= 3 {
                    // Few decades: also 2 and 5 times each power of ten.
                    let k0 = lo.floor() as i32;
                    let k1 = hi.floor() as i32;
                    let extra = (k0..=k1)
                        .flat_map(|k| [2f64, 5.0].map(|m| k as f64 + m.log10()))
                        .filter(|t| (lo..=hi).contains(t));
                    ticks.extend(extra);
                    ticks.sort_by(f64::total_cmp);
                }
                AxisLayout {
                    range: (lo, hi),
                    ticks,
                    step: None,
                    axis,
                }
            } else {
                // Less than two decades: nice values of the data, placed logarithmically.
                let (a, b) = (10f64.powf(lo), 10f64.powf(hi));
                let step = nice_step(b - a);
                let ticks = ticks(a, b, step)
                    .into_iter()
                    .filter(|&t| t > 0.0)
                    .map(f64::log10)
                    .collect();
                AxisLayout {
                    range: (lo, hi),
                    ticks,
                    step: Some(step),
                    axis,
                }
            }
        }
    }
}

/// A 1, 2 or 5 times a power of ten that cuts `span` into about 4 to 8 pieces.
fn nice_step(span: f64) -> f64 {
    let raw = span / 6.0;
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    p * if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    }
}

/// Multiples of `step` in `[lo, hi]`.
fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Text of the tick at plot coordinate `v`.
fn tick_label(v: f64, layout: &AxisLayout) -> String {
    match (layout.axis, layout.step) {
        (Axis::Linear, Some(step)) => number_label(v, step),
        (Axis::Log, Some(step)) => number_label(10f64.powf(v), step),
        (_, None) => {
            // A tick at m · 10^k with m ∈ {1, 2, 5}.
            let k = (v + 1e-9).floor();
            let m = 10f64.powf(v - k).round() as u32;
            let k = k as i32;
            match (m, k) {
                (1, _) => decade_label(k),
                (_, -3..=4) => number_label(f64::from(m) * 10f64.powi(k), 10f64.powi(k)),
                _ => format!("{m}e{k}"),
            }
        }
    }
}

/// `v` with as many digits as the tick spacing `step` needs.
fn number_label(v: f64, step: f64) -> String {
    let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
    let big = v.abs().max(step);
    if (1e-3..1e5).contains(&big) && step >= 1e-3 {
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    } else {
        let digits = (v.abs().max(step).log10().floor() - step.log10().floor()).max(0.0) as usize;
        format!("{v:.digits$e}")
    }
}

/// `10^k` as a plain number for small `|k|`, as `1e{k}` otherwise.
fn decade_label(k: i32) -> String {
    match k {
        0..=4 => format!("{}", 10u32.pow(k as u32)),
        -3..=-1 => format!("{}", 10f64.powi(k)),
        _ => format!("1e{k}"),
    }
}

/// A linear plotters axis whose tick marks are the ones chosen by [`layout`].
struct Ticked {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl Ticked {
    fn new(layout: &AxisLayout) -> Self {
        Ticked {
            inner: (layout.range.0..layout.range.1).into(),
            ticks: layout.ticks.clone(),
        }
    }
}

impl Ranged for Ticked {
    // Labels come from `tick_label` through the mesh's label formatters.
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        // Bold grid lines and labels at the ticks; no light grid lines.
        if hint.weight().allow_light_points() {
            vec![]
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

type Coords = Cartesian2d<Ticked, Ticked>;

fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    chart: &Chart,
    prep: &Prepared,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let mut ctx: ChartContext<'_, DB, Coords> = ChartBuilder::on(area)
        .caption(&chart.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(Ticked::new(&prep.x), Ticked::new(&prep.y))
        .map_err(draw_err)?;

    let x_fmt = |v: &f64| tick_label(*v, &prep.x);
    let y_fmt = |v: &f64| tick_label(*v, &prep.y);
    ctx.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .bold_line_style(BLACK.mix(0.12))
        .draw()
        .map_err(draw_err)?;

    let mut labelled = false;
    for curve in &prep.curves {
        let colour = curve.colour;
        let markers = curve.markers;
        if !curve.name.is_empty() {
            // The legend entry hangs on an empty series, so that a curve broken
            // into several pieces (or with no drawable point) has exactly one.
            let name = if curve.segments.is_empty() {
                format!("{} (no data)", curve.name)
            } else {
                curve.name.clone()
            };
            let anno = ctx
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(draw_err)?
                .label(name);
            let line = move |x: i32, y: i32| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            };
            if markers {
                // Parts of a composed element are placed relative to its anchor.
                anno.legend(move |(x, y)| {
                    EmptyElement::at((x, y)) + line(0, 0) + Circle::new((10, 0), 4, colour.filled())
                });
            } else {
                anno.legend(move |(x, y)| line(x, y));
            }
            labelled = true;
        }
        let width = if markers { 1 } else { 2 };
        for segment in &curve.segments {
            ctx.draw_series(LineSeries::new(
                segment.iter().copied(),
                colour.stroke_width(width),
            ))
            .map_err(draw_err)?;
        }
        if markers {
            let points = curve.segments.iter().flatten().copied();
            ctx.draw_series(points.map(|p| Circle::new(p, 4, colour.filled())))
                .map_err(draw_err)?;
        }
    }
    if labelled {
        let position = legend_corner(prep, ctx.plotting_area().dim_in_pixel());
        ctx.configure_series_labels()
            .position(position)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(draw_err)?;
    }
    Ok(())
}

/// The corner of the plot where the legend box covers the least of the curves.
fn legend_corner(prep: &Prepared, (width, height): (u32, u32)) -> SeriesLabelPosition {
    let named: Vec<&Curve> = prep.curves.iter().filter(|c| !c.name.is_empty()).collect();
    let chars = named.iter().map(|c| c.name.len() + 10).max().unwrap_or(0);
    // plotters' own estimate of text width without fonts, plus glyph and margins.
    let box_w = (6.0 * chars as f64 + 50.0) / f64::from(width.max(1));
    let box_h = (20.0 * named.len() as f64 + 30.0) / f64::from(height.max(1));
    let (x0, x1) = prep.x.range;
    let (y0, y1) = prep.y.range;
    let unit = |(x, y): (f64, f64)| ((x - x0) / (x1 - x0), (y - y0) / (y1 - y0));
    let corners = [
        (
            SeriesLabelPosition::UpperRight,
            (1.0 - box_w, 1.0),
            (1.0 - box_h, 1.0),
        ),
        (
            SeriesLabelPosition::UpperLeft,
            (0.0, box_w),
            (1.0 - box_h, 1.0),
        ),
        (
            SeriesLabelPosition::LowerRight,
            (1.0 - box_w, 1.0),
            (0.0, box_h),
        ),
        (SeriesLabelPosition::LowerLeft, (0.0, box_w), (0.0, box_h)),
    ];
    let mut hits = [0usize; 4];
    for segment in prep.curves.iter().flat_map(|c| &c.segments) {
        let samples = segment.windows(2).flat_map(|w| {
            (0..8).map(move |i| {
                let t = f64::from(i) / 8.0;
                (
                    w[0].0 + t * (w[1].0 - w[0].0),
                    w[0].1 + t * (w[1].1 - w[0].1),
                )
            })
        });
        for p in samples.chain(segment.last().copied()) {
            let (u, v) = unit(p);
            for (hit, (_, (ua, ub), (va, vb))) in hits.iter_mut().zip(&corners) {
                if (*ua..=*ub).contains(&u) && (*va..=*vb).contains(&v) {
                    *hit += 1;
                }
            }
        }
    }
    let best = (0..4).min_by_key(|&i| hits[i]).unwrap_or(0);
    corners
        .into_iter()
        .nth(best)
        .map_or(SeriesLabelPosition::UpperRight, |c| c.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(name: &str, x: Vec<f64>, y: Vec<f64>) -> Series {
        Series {
            name: name.into(),
            x,
            y,
        }
    }

    fn grid() -> Vec<Chart> {
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
        let n = [5.0, 10.0, 20.0, 40.0, 80.0];
        (0..4)
            .map(|c| Chart {
                title: format!("chart number {c}"),
                x_label: format!("x label {c}"),
                y_label: format!("y label {c}"),
                x_axis: if c == 3 { Axis::Log } else { Axis::Linear },
                y_axis: if c == 3 { Axis::Log } else { Axis::Linear },
                series: if c == 3 {
                    vec![series(
                        "error vs N",
                        n.to_vec(),
                        n.iter().map(|n| 1.0 / (n * n)).collect(),
                    )]
                } else {
                    vec![
                        series(
                            &format!("sin {c}"),
                            t.clone(),
                            t.iter().map(|t| (t * (c + 1) as f64).sin()).collect(),
                        ),
                        series(
                            &format!("cos {c}"),
                            t.clone(),
                            t.iter().map(|t| t.cos()).collect(),
                        ),
                    ]
                },
            })
            .collect()
    }

    #[test]
    fn plot_renders_a_two_by_two_grid() {
        let charts = grid();
        let svg = render_svg(&charts, 2, 1000, 400).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..100.min(svg.len())]);
        assert!(svg.contains("height=\"800\""), "two rows of 400 px");
        for c in 0..4 {
            for s in [
                format!("chart number {c}"),
                format!("x label {c}"),
                format!("y label {c}"),
            ] {
                assert!(svg.contains(&s), "missing {s:?}");
            }
        }
        for name in ["sin 0", "cos 0", "sin 1", "cos 2", "error vs N"] {
            assert!(
                svg.contains(&format!(">\n{name}\n<")) || svg.contains(name),
                "{name}"
            );
        }
        assert!(svg.contains("<polyline") || svg.contains("<path"));
        // The 5-point convergence series has markers, the long ones none.
        assert_eq!(
            svg.matches("<circle").count(),
            5 + 1,
            "5 markers + 1 legend dot"
        );
        // Distinct colours for the two series of a chart.
        assert!(
            svg.contains("#1F77B4") && svg.contains("#FF7F0E"),
            "palette colours"
        );
    }

    #[test]
    fn plot_log_axis_spans_twelve_decades_and_skips_bad_points() {
        let h: Vec<f64> = (0..=12).map(|k| 10f64.powi(-k)).collect();
        let mut y = h.clone();
        let mut x = h.clone();
        // A zero and a negative value (not drawable on a log axis) and a NaN.
        y[3] = 0.0;
        y[5] = -1.0;
        x[7] = f64::NAN;
        let chart = Chart {
            title: "log log".into(),
            x_label: "h".into(),
            y_label: "error".into(),
            x_axis: Axis::Log,
            y_axis: Axis::Log,
            series: vec![
                series("data", x, y),
                series("inf", vec![1.0, 2.0], vec![f64::INFINITY, 1e-6]),
            ],
        };
        let svg = render_svg(&[chart], 1, 600, 400).unwrap();
        for label in ["1e-12", "0.01", "1e-6", "log log", "data"] {
            assert!(svg.contains(label), "missing {label:?}");
        }
        // 10 drawable points of "data" and 1 of "inf", 2 legend dots.
        assert_eq!(svg.matches("<circle").count(), 10 + 1 + 2);
        // Broken at the three skipped points: three or four line pieces for "data".
        assert!(svg.matches("<polyline").count() >= 3);
        let decades = layout((-12.0, 0.0), Axis::Log);
        let t = &decades.ticks;
        assert!(
            t.len() <= 9 && t.contains(&-12.0) && t.contains(&0.0),
            "{t:?}"
        );
        assert!(t.iter().all(|t| t.fract() == 0.0));
        // Very many decades: still a handful of whole-decade ticks.
        let wide = layout((-300.0, 300.0), Axis::Log);
        assert!((2..=9).contains(&wide.ticks.len()), "{:?}", wide.ticks);
        assert_eq!(decade_label(-300), "1e-300");
    }

    #[test]
    fn plot_narrow_and_degenerate_ranges() {
        let chart = Chart {
            title: "narrow".into(),
            y_axis: Axis::Log,
            series: vec![
                series("a", vec![0.0, 1.0, 2.0], vec![2.0, 3.0, 5.0]),
                series("b", vec![1.0], vec![3.0]),
                series("", vec![1.0], vec![4.0]),
            ],
            ..Chart::default()
        };
        let svg = render_svg(&[chart], 3, 500, 300).unwrap();
        assert!(
            svg.contains(">\n2.0\n<") || svg.contains("2.0"),
            "linear labels on a short log axis"
        );
        let flat = layout((3.0, 3.0), Axis::Linear);
        assert!(flat.range.0 < 3.0 && flat.range.1 > 3.0 && !flat.ticks.is_empty());
        assert_eq!(number_label(-1.1e-17, 0.5), "0.0");
        assert_eq!(number_label(3e-7, 1e-7), "3e-7");
        assert_eq!(number_label(1.5e-6, 5e-8), "1.50e-6");
        assert_eq!(number_label(250000.0, 50000.0), "2.5e5");
    }

    #[test]
    fn plot_errors_name_the_chart() {
        let empty = Chart {
            title: "nothing here".into(),
            y_axis: Axis::Log,
            series: vec![
                series("zeros", vec![1.0, 2.0], vec![0.0, -3.0]),
                series("none", vec![], vec![]),
            ],
            ..Chart::default()
        };
        let ok = grid().remove(0);
        match render_svg(&[ok.clone(), empty], 2, 800, 300) {
            Err(PlotError::Empty { chart }) => assert_eq!(chart, "nothing here"),
            other => panic!("expected Empty, got {other:?}"),
        }
        let mut bad = ok.clone();
        bad.series[0].y.pop();
        assert!(matches!(
            render_svg(&[bad], 1, 800, 300),
            Err(PlotError::Length { .. })
        ));
        assert!(matches!(
            render_svg(&[], 1, 800, 300),
            Err(PlotError::Layout(_))
        ));
        assert!(matches!(
            render_svg(std::slice::from_ref(&ok), 0, 800, 300),
            Err(PlotError::Layout(_))
        ));
        let dir = std::env::temp_dir().join(format!("dmoc-plot-test-{}", std::process::id()));
        let err =
            write_svg(&dir.join("no/such/dir/x.svg"), std::slice::from_ref(&ok), 1).unwrap_err();
        assert!(matches!(err, PlotError::Io { .. }) && err.to_string().contains("x.svg"));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("grid.svg");
        write_svg(&path, &grid(), 2).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("width=\"1120\"") && text.contains("chart number 3"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
