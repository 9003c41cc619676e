//! Plots (PNG and SVG) with plotters and an embedded font (DejaVu Sans, `assets/`), so that they
//! render identically on a machine without any installed font.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

/// Register the embedded DejaVu Sans as "sans-serif" (once).
pub fn init_font() {
    FONT.call_once(|| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        )
        .map_err(|_| ())
        .expect("the embedded font is valid");
    });
}

/// Image size of every plot (pixels).
pub const SIZE: (u32, u32) = (960, 640);

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// One curve.
#[derive(Debug, Clone)]
pub struct Line {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Index into the palette.
    pub color: usize,
    pub dashed: bool,
    /// Draw markers at the points (for sparse data such as Fig. 11).
    pub markers: bool,
}

/// A line plot.
#[derive(Debug, Clone, Default)]
pub struct LinePlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub lines: Vec<Line>,
    /// Label x ticks as 10^x (x holds log10 of the quantity).
    pub log10_x: bool,
    /// Where the x ticks go (in the quantity, not its log10), instead of evenly spaced ones.
    pub x_ticks: Option<Vec<f64>>,
    /// Where the legend goes.
    pub legend: Legend,
}

/// Legend corner.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Legend {
    #[default]
    UpperRight,
    LowerRight,
    LowerLeft,
}

/// Particles coloured by a scalar: a symmetric blue–white–red scale ±`vmax` (vorticity) or, when
/// not `symmetric`, a white–blue one over [0, vmax] (a speed).
#[derive(Debug, Clone, Default)]
pub struct ScatterPlot {
    pub title: String,
    pub points: Vec<(f64, f64, f64)>,
    pub vmax: f64,
    pub symmetric: bool,
    /// The colour bar's label.
    pub label: String,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
}

type PlotResult = Result<(), String>;

fn bounds(lines: &[Line]) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for l in lines {
        for &(x, y) in &l.points {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if !x0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = |a: f64, b: f64, f: f64| {
        let d = if b > a {
            (b - a) * f
        } else {
            a.abs().max(1e-12) * 0.1
        };
        (a - d, b + d)
    };
    (pad(x0, x1, 0.02), pad(y0, y1, 0.06))
}

/// The "nice" step (1, 2 or 5 × 10^k) of at most `n` ticks over [a, b], as plotters chooses it.
fn nice_step(a: f64, b: f64, n: usize) -> f64 {
    let raw = (b - a).abs().max(1e-300) / n as f64;
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let f = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    f * p
}

/// A tick label for `v` on an axis of ticks `step` apart whose values reach `mag`: as many
/// decimals as the step needs, in scientific notation for very small or large values; never
/// "-0".
pub fn tick_label(v: f64, step: f64, mag: f64) -> String {
    if v.abs() < 1e-9 * step {
        return "0".into();
    }
    let digits = |x: f64| x.abs().log10().floor();
    if !(1e-3..1e5).contains(&mag) {
        let d = (digits(mag) - digits(step)).max(0.0) as usize;
        format!("{:.*e}", d, v)
    } else {
        let d = (-digits(step)).max(0.0) as usize;
        format!("{:.*}", d, v)
    }
}

fn draw_lines<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, p: &LinePlot) -> PlotResult {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let ((x0, x1), (y0, y1)) = bounds(&p.lines);
    // plotters places at most LABELS ticks at nice values; the labels get the decimals of its
    // step
    const LABELS: usize = 10;
    let (xstep, ystep) = (nice_step(x0, x1, LABELS), nice_step(y0, y1, LABELS));
    let (xmag, ymag) = (x0.abs().max(x1.abs()), y0.abs().max(y1.abs()));
    let mut chart = ChartBuilder::on(&root)
        .caption(&p.title, ("sans-serif", 26))
        .margin(16)
        .x_label_area_size(56)
        .y_label_area_size(96)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let fixed_x = p.x_ticks.is_some();
    let fmt_x = |v: &f64| tick_label(*v, xstep, xmag);
    let fmt_y = |v: &f64| tick_label(*v, ystep, ymag);
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .x_labels(if fixed_x { 0 } else { LABELS })
        .y_labels(LABELS)
        .x_label_formatter(&fmt_x)
        .y_label_formatter(&fmt_y)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    for l in &p.lines {
        let color = PALETTE[l.color % PALETTE.len()];
        let style = ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        let pts: Vec<(f64, f64)> = l
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        let anno = if l.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts.clone(), 10, 6, style))
                .map_err(err)?
        } else {
            chart
                .draw_series(LineSeries::new(pts.clone(), style))
                .map_err(err)?
        };
        // a reference is dashed in the legend too
        let dashed = l.dashed;
        anno.label(&l.label).legend(move |(x, y)| {
            let (a, b) = if dashed { (9, 15) } else { (24, 24) };
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (a, 0)], style)
                + PathElement::new(vec![(b, 0), (24, 0)], style)
        });
        if l.markers {
            chart
                .draw_series(
                    pts.iter()
                        .map(|&(x, y)| Circle::new((x, y), 4, color.filled())),
                )
                .map_err(err)?;
        }
    }
    if let Some(t) = &p.x_ticks {
        // ticks at the given values (e.g. the Reynolds numbers of a log axis), drawn by hand
        for &v in t {
            let x = if p.log10_x { v.log10() } else { v };
            if !(x >= x0 && x <= x1) {
                continue;
            }
            let (px, py) = chart.backend_coord(&(x, y0));
            let label = if v.fract() == 0.0 && v.abs() < 1e15 {
                format!("{}", v as i64)
            } else {
                format!("{v}")
            };
            root.draw(&PathElement::new(vec![(px, py), (px, py + 6)], BLACK))
                .map_err(err)?;
            root.draw(&Text::new(
                label,
                (px, py + 10),
                ("sans-serif", 18)
                    .into_font()
                    .into_text_style(&root)
                    .pos(Pos::new(HPos::Center, VPos::Top)),
            ))
            .map_err(err)?;
        }
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 18))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(match p.legend {
            Legend::UpperRight => SeriesLabelPosition::UpperRight,
            Legend::LowerRight => SeriesLabelPosition::LowerRight,
            Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
        })
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// White–blue map of v/vmax ∈ [0, 1].
fn sequential(v: f64) -> RGBColor {
    let t = v.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(lerp(255.0, 8.0), lerp(255.0, 48.0), lerp(255.0, 107.0))
}

/// Blue–white–red map of v/vmax ∈ [-1, 1].
fn diverging(v: f64) -> RGBColor {
    let t = v.clamp(-1.0, 1.0);
    let lerp = |a: f64, b: f64, s: f64| (a + (b - a) * s).round() as u8;
    if t < 0.0 {
        let s = -t;
        RGBColor(
            lerp(255.0, 33.0, s),
            lerp(255.0, 102.0, s),
            lerp(255.0, 172.0, s),
        )
    } else {
        RGBColor(
            lerp(255.0, 178.0, t),
            lerp(255.0, 24.0, t),
            lerp(255.0, 43.0, t),
        )
    }
}

fn draw_scatter<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, p: &ScatterPlot) -> PlotResult {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let (main, bar) = root.split_horizontally(SIZE.0 - 110);
    let mut chart = ChartBuilder::on(&main)
        .caption(&p.title, ("sans-serif", 24))
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(p.x_range.0..p.x_range.1, p.y_range.0..p.y_range.1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("x / H")
        .y_desc("z / H")
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .disable_mesh()
        .draw()
        .map_err(err)?;
    let vmax = if p.vmax > 0.0 { p.vmax } else { 1.0 };
    let colour = |v: f64| {
        if p.symmetric {
            diverging(v / vmax)
        } else {
            sequential(v / vmax)
        }
    };
    let vmin = if p.symmetric { -vmax } else { 0.0 };
    // grey background so that particles with ω ≈ 0 (white) stay visible
    chart
        .plotting_area()
        .fill(&RGBColor(200, 200, 200))
        .map_err(err)?;
    // about 0.4 of the particle spacing on screen (unit-area fluid, ~400 px per H)
    let radius = ((150.0 / (p.points.len().max(1) as f64).sqrt()).round() as i32).clamp(1, 6);
    chart
        .draw_series(
            p.points
                .iter()
                .map(|&(x, z, v)| Circle::new((x, z), radius, colour(v).filled())),
        )
        .map_err(err)?;
    // colour bar
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(60)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, vmin..vmax)
        .map_err(err)?;
    cb.configure_mesh()
        .disable_x_axis()
        .disable_mesh()
        .y_desc(&p.label)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(err)?;
    let n = 100;
    cb.draw_series((0..n).map(|i| {
        let a = vmin + (vmax - vmin) * i as f64 / n as f64;
        let b = vmin + (vmax - vmin) * (i + 1) as f64 / n as f64;
        Rectangle::new([(0.0, a), (1.0, b)], colour(0.5 * (a + b)).filled())
    }))
    .map_err(err)?;
    root.present().map_err(err)
}

/// `stem` + `.ext` (names such as `eps0.1` contain dots, so `with_extension` would cut them).
pub fn with_suffix(stem: &Path, ext: &str) -> std::path::PathBuf {
    let mut s = stem.as_os_str().to_os_string();
    s.push(".");
    s.push(ext);
    s.into()
}

fn write_png(path: &Path, buf: &[u8]) -> Result<(), String> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, SIZE.0, SIZE.1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(buf).map_err(|e| e.to_string())?;
    }
    sph_energy::output::atomic_write(path, &out).map_err(|e| format!("{}: {e}", path.display()))
}

/// Draw the same picture into a PNG (through an RGB buffer and the png encoder) and an SVG.
fn render(
    stem: &Path,
    png_draw: impl FnOnce(DrawingArea<BitMapBackend, Shift>) -> PlotResult,
    svg_draw: impl FnOnce(DrawingArea<SVGBackend, Shift>) -> PlotResult,
) -> Result<(), String> {
    init_font();
    let mut buf = vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize];
    png_draw(BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area())?;
    write_png(&with_suffix(stem, "png"), &buf)?;
    let mut svg = String::new();
    svg_draw(SVGBackend::with_string(&mut svg, SIZE).into_drawing_area())?;
    sph_energy::output::atomic_write(&with_suffix(stem, "svg"), svg.as_bytes())
        .map_err(|e| e.to_string())
}

/// Write `stem.png` and `stem.svg` of a line plot.
pub fn line_plot(stem: &Path, p: &LinePlot) -> Result<(), String> {
    render(stem, |a| draw_lines(a, p), |a| draw_lines(a, p))
}

/// Write `stem.png` and `stem.svg` of a particle scatter plot.
pub fn scatter_plot(stem: &Path, p: &ScatterPlot) -> Result<(), String> {
    render(stem, |a| draw_scatter(a, p), |a| draw_scatter(a, p))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tick labels carry the decimals of the step, no more, never "-0", and switch to scientific
    /// notation for residual-sized values (the residual plot labelled 0 as "-0.0" and -1e-5 as
    /// "0.0").
    #[test]
    fn tick_labels_say_what_the_ticks_are() {
        let step = nice_step(-6e-4, 0.0, 10);
        assert_eq!(step, 1e-4);
        assert_eq!(tick_label(-0.0, step, 6e-4), "0");
        assert_eq!(tick_label(1e-18, step, 6e-4), "0");
        assert_eq!(tick_label(-1e-4, step, 6e-4), "-1e-4");
        assert_eq!(tick_label(-5e-4, step, 6e-4), "-5e-4");
        assert_eq!(tick_label(-5e-4, 5e-5, 6e-4), "-5.0e-4");
        let step = nice_step(-0.13, 0.0, 10);
        assert_eq!(step, 0.02);
        assert_eq!(tick_label(-0.04, step, 0.13), "-0.04");
        assert_eq!(tick_label(0.6, nice_step(0.0, 0.6, 10), 0.6), "0.6");
        assert_eq!(
            tick_label(2000.0, nice_step(0.0, 2000.0, 10), 2000.0),
            "2000"
        );
    }
}
