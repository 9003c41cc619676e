//! Particle pictures: particles coloured by a scalar, x and z to one scale, the walls and
//! solids drawn over them, a colour bar with its label.

use super::*;

/// Particles coloured by a scalar: a symmetric blue–white–red scale ±`vmax` (vorticity) or, when
/// not `symmetric`, a white–blue one over [0, vmax] (a speed). x and z are drawn to the same
/// scale; the box's walls and the solids are drawn over the particles.
#[derive(Debug, Clone, Default)]
pub struct ScatterPlot {
    pub title: String,
    pub points: Vec<(f64, f64, f64)>,
    pub vmax: f64,
    pub symmetric: bool,
    /// The colour bar's label (with its unit).
    pub label: String,
    pub x_label: String,
    pub y_label: String,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    /// The particle spacing Δx (the dots' size).
    pub dx: f64,
    /// Wall sides of the box, as segments.
    pub walls: Vec<[(f64, f64); 2]>,
    /// Solid polygons.
    pub solids: Vec<Vec<(f64, f64)>>,
}

impl ScatterPlot {
    /// The image size: 1100 px wide, as tall as x and z to one scale need (within 360–1000 px;
    /// beyond, the shorter range is widened instead).
    pub fn size(&self) -> (u32, u32) {
        let (w, h) = (
            self.x_range.1 - self.x_range.0,
            self.y_range.1 - self.y_range.0,
        );
        let plot_w = 1100.0 - SCATTER_FIXED.0 as f64;
        let plot_h = if w > 0.0 && h > 0.0 {
            plot_w * h / w
        } else {
            plot_w
        };
        (
            1100,
            (plot_h + SCATTER_FIXED.1 as f64).clamp(360.0, 1000.0) as u32,
        )
    }
}

/// Pixels of a scatter plot besides its plotting area: (colour bar, label areas and margins
/// across; title, label area and margins down).
const SCATTER_FIXED: (u32, u32) = (130 + 70 + 28, 50 + 28 + 44);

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
    let (w, _) = root.dim_in_pixel();
    let (main, bar) = root.split_horizontally(w.saturating_sub(130));
    let main = main.titled(&p.title, ("sans-serif", 22)).map_err(err)?;
    // measure the plotting area, then widen the shorter range so that x and z have one scale
    let (px, py) = ChartBuilder::on(&main)
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(err)?
        .plotting_area()
        .get_pixel_range();
    let (wpx, hpx) = (
        (px.end - px.start).max(1) as f64,
        (py.end - py.start).max(1) as f64,
    );
    let (mut xr, mut yr) = (p.x_range, p.y_range);
    let (sx, sy) = ((xr.1 - xr.0) / wpx, (yr.1 - yr.0) / hpx);
    if sx > sy {
        let grow = 0.5 * (sx * hpx - (yr.1 - yr.0));
        yr = (yr.0 - grow, yr.1 + grow);
    } else {
        let grow = 0.5 * (sy * wpx - (xr.1 - xr.0));
        xr = (xr.0 - grow, xr.1 + grow);
    }
    let scale = wpx / (xr.1 - xr.0); // pixels per length unit
    let mut chart = ChartBuilder::on(&main)
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(err)?;
    let (xstep, ystep) = (nice_step(xr.0, xr.1, 8), nice_step(yr.0, yr.1, 8));
    let (xmag, ymag) = (xr.0.abs().max(xr.1.abs()), yr.0.abs().max(yr.1.abs()));
    let fmt_x = |v: &f64| tick_label(*v, xstep, xmag);
    let fmt_y = |v: &f64| tick_label(*v, ystep, ymag);
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&fmt_x)
        .y_label_formatter(&fmt_y)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .disable_mesh()
        .draw()
        .map_err(err)?;
    let colour = |v: f64| colour_of(p, v);
    // grey background so that particles with ω ≈ 0 (white) stay visible
    chart
        .plotting_area()
        .fill(&RGBColor(200, 200, 200))
        .map_err(err)?;
    // dots of 0.45 Δx on screen, at least a pixel
    let radius = ((0.45 * p.dx * scale).round() as i32).clamp(1, 12);
    chart
        .draw_series(
            p.points
                .iter()
                .map(|&(x, z, v)| Circle::new((x, z), radius, colour(v).filled())),
        )
        .map_err(err)?;
    let dark = RGBColor(60, 60, 60);
    for poly in &p.solids {
        chart
            .draw_series(std::iter::once(Polygon::new(poly.clone(), dark.filled())))
            .map_err(err)?;
    }
    for seg in &p.walls {
        chart
            .draw_series(std::iter::once(PathElement::new(
                seg.to_vec(),
                ShapeStyle {
                    color: dark.to_rgba(),
                    filled: false,
                    stroke_width: 4,
                },
            )))
            .map_err(err)?;
    }
    draw_colour_bar(&bar, p)?;
    root.present().map_err(err)
}

/// The colour range of a scatter plot: ±vmax, or [0, vmax].
fn colour_range(p: &ScatterPlot) -> (f64, f64) {
    let vmax = if p.vmax > 0.0 { p.vmax } else { 1.0 };
    (if p.symmetric { -vmax } else { 0.0 }, vmax)
}

/// The colour of the value `v` on the plot's scale.
fn colour_of(p: &ScatterPlot, v: f64) -> RGBColor {
    let vmax = colour_range(p).1;
    if p.symmetric {
        diverging(v / vmax)
    } else {
        sequential(v / vmax)
    }
}

/// The colour bar, its ticks as far apart as their labels need.
fn draw_colour_bar<DB: DrawingBackend>(
    bar: &DrawingArea<DB, Shift>,
    p: &ScatterPlot,
) -> PlotResult {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (vmin, vmax) = colour_range(p);
    let colour = |v: f64| colour_of(p, v);
    let mut cb = ChartBuilder::on(bar)
        .margin_top(60)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..1.0, vmin..vmax)
        .map_err(err)?;
    let cstep = nice_step(vmin, vmax, 6);
    let fmt_c = |v: &f64| tick_label(*v, cstep, vmax.abs());
    cb.configure_mesh()
        .disable_x_axis()
        .disable_mesh()
        .y_labels(6)
        .y_label_formatter(&fmt_c)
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
    Ok(())
}

/// Write `stem.png` and `stem.svg` of a particle scatter plot.
pub fn scatter_plot(stem: &Path, p: &ScatterPlot) -> Result<(), String> {
    render(
        stem,
        p.size(),
        |a| draw_scatter(a, p),
        |a| draw_scatter(a, p),
    )
}
