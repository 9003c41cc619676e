//! Plots (PNG and SVG) with plotters and an embedded font (DejaVu Sans, `assets/`), so that they
//! render identically on a machine without any installed font.

use plotters::coord::Shift;
use plotters::prelude::*;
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

/// Particles coloured by a scalar (e.g. vorticity), symmetric colour scale ±`vmax`.
#[derive(Debug, Clone, Default)]
pub struct ScatterPlot {
    pub title: String,
    pub points: Vec<(f64, f64, f64)>,
    pub vmax: f64,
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

fn draw_lines<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, p: &LinePlot) -> PlotResult {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let ((x0, x1), (y0, y1)) = bounds(&p.lines);
    let mut chart = ChartBuilder::on(&root)
        .caption(&p.title, ("sans-serif", 26))
        .margin(16)
        .x_label_area_size(56)
        .y_label_area_size(88)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let fmt_x = |v: &f64| {
        if p.log10_x {
            format!("{:.0}", 10f64.powf(*v))
        } else {
            format!("{v:.3}")
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string()
        }
    };
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .x_label_formatter(&fmt_x)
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
        anno.label(&l.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
        if l.markers {
            chart
                .draw_series(
                    pts.iter()
                        .map(|&(x, y)| Circle::new((x, y), 4, color.filled())),
                )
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
                .map(|&(x, z, v)| Circle::new((x, z), radius, diverging(v / vmax).filled())),
        )
        .map_err(err)?;
    // colour bar
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(60)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, -vmax..vmax)
        .map_err(err)?;
    cb.configure_mesh()
        .disable_x_axis()
        .disable_mesh()
        .y_desc("ω √(H/g)")
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(err)?;
    let n = 100;
    cb.draw_series((0..n).map(|i| {
        let a = -vmax + 2.0 * vmax * i as f64 / n as f64;
        let b = -vmax + 2.0 * vmax * (i + 1) as f64 / n as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            diverging(0.5 * (a + b) / vmax).filled(),
        )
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
