//! The plots of one run, any case (`sph-energy plot RUN_DIR`, or `--plots` at the end of a run;
//! into `RUN_DIR/plots/`): the energy budget term by term (ΔE_δ with δ-SPH), its residuals, the gauges of probes.csv, the decomposition where
//! it was evaluated, particle pictures of a field at the snapshot times; linear theory dashed
//! where the case has one (the standing wave).

use crate::plots::{LinePlot, ScatterPlot, scatter_plot, with_suffix};
use crate::run_curves::{
    budget_lines, decomposition_lines, energy_scale_name, loss_lines, loss_note, residual_lines,
};
use crate::run_data::{ReportError, RunData, input, line, plot};
use sph_energy::output::{read_pvd, read_vtu};
use std::path::{Path, PathBuf};

/// Most particle pictures of one run.
const MAX_PICTURES: usize = 6;

/// The snapshots to draw: with `at`, the one nearest each of those times; else the first, the
/// last, and evenly spaced between (at most [`MAX_PICTURES`]), for a standing wave the one at
/// T_lin/4 too (the paper's Figs 2, 4).
pub(crate) fn pick(entries: &[(f64, String)], quarter: Option<f64>, at: &[f64]) -> Vec<usize> {
    let n = entries.len();
    if n == 0 {
        return Vec::new();
    }
    if !at.is_empty() {
        let nearest = |t: f64| {
            (0..n)
                .min_by(|&a, &b| {
                    (entries[a].0 - t)
                        .abs()
                        .total_cmp(&(entries[b].0 - t).abs())
                })
                .expect("entries are not empty")
        };
        let mut pick: Vec<usize> = at.iter().map(|&t| nearest(t)).collect();
        pick.sort_unstable();
        pick.dedup();
        return pick;
    }
    let k = MAX_PICTURES.min(n);
    let mut pick: Vec<usize> = if k == 1 {
        vec![0]
    } else {
        (0..k).map(|j| j * (n - 1) / (k - 1)).collect()
    };
    if let Some(q) = quarter
        && let Some(i) = entries.iter().position(|(t, _)| (t - q).abs() < 1e-6 * q)
    {
        pick.push(i);
    }
    pick.sort_unstable();
    pick.dedup();
    pick
}

/// Particle pictures of a run at its snapshot times: the vorticity where the decomposition wrote
/// it (a symmetric scale), else the speed |u|; x and z to one scale, the walls and the solids
/// drawn, and one colour range for all pictures of the run (the 99th percentile of |value| over
/// them), so that two frames compare; `at` as in [`pick`].
pub(crate) fn particle_plots(
    run: &RunData,
    out: &Path,
    prefix: &str,
    at: &[f64],
) -> Result<Vec<PathBuf>, ReportError> {
    let pvd = run.dir.join("snapshots.pvd");
    let Ok(entries) = read_pvd(&pvd) else {
        return Ok(Vec::new());
    };
    let quarter = run.meta.as_ref().map(|m| 0.25 * m.t_lin);
    let d = &run.case.domain;
    // the frames first, for their common colour range
    let mut frames = Vec::new();
    for i in pick(&entries, quarter, at) {
        let (t, file) = &entries[i];
        let path = run.dir.join(file);
        let data = read_vtu(&path).map_err(|e| input(&path, e))?;
        let Some((_, pts)) = data.get("Points") else {
            continue;
        };
        let (name, values, symmetric) = match (data.get("vorticity"), data.get("velocity")) {
            (Some((_, w)), _) => ("vorticity", w.to_vec(), true),
            (None, Some((_, u))) => (
                "speed",
                u.chunks(3)
                    .map(|c| (c[0] * c[0] + c[1] * c[1]).sqrt())
                    .collect(),
                false,
            ),
            _ => continue,
        };
        let points: Vec<(f64, f64, f64)> = (0..values.len())
            .map(|k| (pts[3 * k], pts[3 * k + 1], values[k]))
            .collect();
        frames.push((i, *t, name, symmetric, points));
    }
    let mut mags: Vec<f64> = frames
        .iter()
        .flat_map(|f| f.4.iter().map(|p| p.2.abs()))
        .collect();
    if mags.is_empty() {
        return Ok(Vec::new());
    }
    mags.sort_by(f64::total_cmp);
    let vmax = mags[(0.99 * (mags.len() - 1) as f64) as usize].max(1e-12);
    let ztop = frames
        .iter()
        .flat_map(|f| f.4.iter().map(|p| p.1))
        .fold(f64::NEG_INFINITY, f64::max);
    let (walls, solids) = geometry(run);
    let what = match &run.meta {
        Some(m) => format!("Re = {}, ε = {}", m.re, m.eps),
        None => run.case.name.clone(),
    };
    let mut files = Vec::new();
    for (i, t, name, symmetric, points) in frames {
        let stem = out.join(format!("{prefix}{name}_{i:03}"));
        let label = if symmetric {
            run.axis("ω", "vorticity")
        } else {
            run.axis("|u|", "velocity")
        };
        scatter_plot(
            &stem,
            &ScatterPlot {
                title: format!("{} of {what}, t = {}", capitalise(name), run.time_text(t)),
                points,
                vmax,
                symmetric,
                label,
                x_label: run.axis("x", "length"),
                y_label: run.axis("z", "length"),
                x_range: (d.x[0], d.x[1]),
                y_range: (d.z[0], d.z[1].min(ztop + 0.05 * (d.z[1] - d.z[0]))),
                dx: run.case.particles.dx,
                walls: walls.clone(),
                solids: solids.clone(),
            },
        )
        .map_err(|message| ReportError::Plot {
            path: stem.display().to_string(),
            message,
        })?;
        files.push(with_suffix(&stem, "png"));
    }
    Ok(files)
}

/// A wall side of the box, from one corner to the other.
type Segment = [(f64, f64); 2];

/// The box's wall sides (as segments) and the solids (as polygons) of the run's case.
fn geometry(run: &RunData) -> (Vec<Segment>, Vec<Vec<(f64, f64)>>) {
    let d = &run.case.domain;
    let (x, z) = (d.x, d.z);
    let sides = [
        (d.x_min, [(x[0], z[0]), (x[0], z[1])]),
        (d.x_max, [(x[1], z[0]), (x[1], z[1])]),
        (d.z_min, [(x[0], z[0]), (x[1], z[0])]),
        (d.z_max, [(x[0], z[1]), (x[1], z[1])]),
    ];
    // the box's wall sides and the thin plates, drawn alike
    let walls = sides
        .into_iter()
        .filter(|(s, _)| s.is_wall())
        .map(|(_, seg)| seg)
        .chain(
            run.case
                .plates
                .iter()
                .map(|p| [(p.from[0], p.from[1]), (p.to[0], p.to[1])]),
        )
        .collect();
    let solids = run
        .case
        .solids
        .iter()
        .map(|s| s.polygon.iter().map(|p| (p[0], p[1])).collect())
        .collect();
    (walls, solids)
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// Options of `sph-energy plot`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlotOptions {
    /// Width (in the case's time) of a centred moving average drawn over each gauge's raw
    /// pressure (impact pressures of SPH carry acoustic noise); none when `None`.
    pub gauge_filter: Option<f64>,
    /// Times (the case's unit) whose nearest snapshots are drawn, instead of the evenly spaced
    /// ones; empty: those.
    pub at: Vec<f64>,
}

/// Plots of one run into `RUN_DIR/plots/`. Returns the PNG files (each has an SVG beside it).
pub fn plot_run(dir: &Path) -> Result<Vec<PathBuf>, ReportError> {
    plot_run_with(dir, PlotOptions::default())
}

/// [`plot_run`] with options.
pub fn plot_run_with(dir: &Path, opts: PlotOptions) -> Result<Vec<PathBuf>, ReportError> {
    if std::fs::read_to_string(dir.join("case.toml"))
        .is_ok_and(|t| sph_energy::case::three_d::is_3d(&t))
    {
        return crate::run_plots_3d::plot_run_3d(dir, opts.gauge_filter, &opts.at);
    }
    let run = RunData::load(dir)?;
    let out = dir.join("plots");
    sph_energy::output::ensure_real_dir(&out).map_err(|source| ReportError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let title = match &run.meta {
        Some(m) => format!("Re = {}, ε = {}, H/Δx = {}", m.re, m.eps, m.resolution),
        None => run.case.name.clone(),
    };
    let (_, t_label) = run.t_unit();
    let (e_value, e_name) = run.energy_unit();
    let e_note = Some(format!(
        "Energies per unit span divided by {e_name} = {} {}",
        sph_energy::text::sig(e_value, 4),
        run.unit("energy")
    ));
    let with_delta = run.energy.iter().any(|r| r.extras.is_some());
    let with_tank = run.energy.iter().any(|r| r.tank.is_some());
    let budget = budget_lines(&run, with_delta, with_tank);
    let mut files = vec![plot(
        &out.join("energy"),
        &LinePlot {
            title: format!("Energy budget, {title}"),
            x_label: t_label.into(),
            y_label: format!("E / {e_name}"),
            lines: budget,
            note: e_note.clone(),
            ..LinePlot::default()
        },
    )?];
    files.push(plot(
        &out.join("residual"),
        &LinePlot {
            title: format!("Energy residual, {title}"),
            x_label: t_label.into(),
            y_label: format!("residual (per {})", energy_scale_name(&run)),
            lines: residual_lines(&run, with_delta, with_tank),
            ..LinePlot::default()
        },
    )?);
    if run.energy.iter().any(|r| r.decomposition.is_some()) {
        files.push(plot(
            &out.join("decomposition"),
            &LinePlot {
                title: format!("Dissipation, {title}"),
                x_label: t_label.into(),
                y_label: format!("ΔE / {e_name}"),
                lines: decomposition_lines(&run, with_delta),
                note: e_note.clone(),
                ..LinePlot::default()
            },
        )?);
    }
    files.push(plot(
        &out.join("losses"),
        &LinePlot {
            title: format!("Energy lost, physics and numerics, {title}"),
            x_label: t_label.into(),
            y_label: format!("lost energy / {e_name}"),
            lines: loss_lines(&run, with_delta),
            note: Some(loss_note(&run, e_name)),
            ..LinePlot::default()
        },
    )?);
    files.extend(gauge_plot(&run, &out, &title, opts.gauge_filter)?);
    files.extend(structure_plots(&run, &out, &title)?);
    files.extend(particle_plots(&run, &out, "", &opts.at)?);
    Ok(files)
}

/// The centred moving average of `pts` (sorted in t) over a window of width `w`.
pub(crate) fn moving_average(pts: &[(f64, f64)], w: f64) -> Vec<(f64, f64)> {
    let (mut lo, mut hi, mut sum) = (0usize, 0usize, 0.0);
    let mut out = Vec::with_capacity(pts.len());
    for &(t, _) in pts {
        while hi < pts.len() && pts[hi].0 <= t + 0.5 * w {
            sum += pts[hi].1;
            hi += 1;
        }
        while pts[lo].0 < t - 0.5 * w {
            sum -= pts[lo].1;
            lo += 1;
        }
        out.push((t, sum / (hi - lo) as f64));
    }
    out
}

/// The pressure of every gauge of probes.csv against time (none without gauges), with a
/// moving average of width `filter` beside each raw trace when asked.
fn gauge_plot(
    run: &RunData,
    out: &Path,
    title: &str,
    filter: Option<f64>,
) -> Result<Option<PathBuf>, ReportError> {
    let path = run.dir.join("probes.csv");
    if !path.exists() {
        return Ok(None);
    }
    let (header, rows) = sph_energy::output::read_csv(&path).map_err(|e| input(&path, e))?;
    let (t_unit, t_label) = run.t_unit();
    let mut lines = Vec::new();
    for (k, (c, h)) in header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.ends_with("_p"))
        .enumerate()
    {
        let raw: Vec<(f64, f64)> = rows
            .iter()
            .filter_map(|r| Some((*r.first()?, *r.get(c)?)))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let name = h.trim_end_matches("_p");
        let scaled = |pts: &[(f64, f64)]| pts.iter().map(|&(t, p)| (t / t_unit, p)).collect();
        match filter {
            Some(w) => {
                // the raw trace in grey behind its mean
                lines.push(line(format!("{name} (raw)"), scaled(&raw), 8, false));
                lines.push(line(
                    format!("{name} (mean over {})", sph_energy::text::num(w)),
                    scaled(&moving_average(&raw, w)),
                    k,
                    false,
                ));
            }
            None => lines.push(line(name, scaled(&raw), k, false)),
        }
    }
    Ok(Some(plot(
        &out.join("gauges"),
        &LinePlot {
            title: format!("Gauge pressures, {title}"),
            x_label: t_label.into(),
            y_label: run.axis("p", "pressure"),
            lines,
            note: filter.map(|w| {
                format!(
                    "Filtered: a centred moving average over {} (plot --gauge-filter)",
                    sph_energy::text::num(w)
                )
            }),
            ..LinePlot::default()
        },
    )?))
}

/// The structure of a run on a rig (none otherwise): its sway X(t), and its energy E_s with the
/// liquid's dissipation beside it; the note gives the equivalent damping ratio of the motion
/// (from the logarithmic decrement of X's successive maxima) and that of the structure with
/// the liquid frozen into a rigid mass, c_s/(2√(k_s (m_s + m_liquid))).
fn structure_plots(run: &RunData, out: &Path, title: &str) -> Result<Vec<PathBuf>, ReportError> {
    let Some(rig) = run.case.tank.as_ref().and_then(|t| t.rig.as_ref()) else {
        return Ok(Vec::new());
    };
    let (t_unit, t_label) = run.t_unit();
    let sway: Vec<(f64, f64)> = run
        .energy
        .iter()
        .filter_map(|r| Some((r.t, r.tank?.x)))
        .collect();
    let e_s0 = 0.5 * rig.stiffness * rig.x0 * rig.x0 + 0.5 * rig.mass * rig.v0 * rig.v0;
    let m_liquid =
        run.case.fluid.rho0 * run.case.particle_count() as f64 * run.case.particles.dx.powi(2);
    let rigid = rig.damping / (2.0 * (rig.stiffness * (rig.mass + m_liquid)).sqrt());
    let zeta = sph_energy::analytic::sloshing::log_decrement_damping(&sway);
    let note = format!(
        "ζ_eq = {} from the decrement of X's maxima; rigid-mass reference c_s/(2√(k_s(m_s + m_l))) = {} (m_l = {})",
        zeta.map_or("– (fewer than two maxima)".into(), |z| format!("{z:.4}")),
        sph_energy::text::sig(rigid, 4),
        sph_energy::text::sig(m_liquid, 4),
    );
    let mut files = vec![plot(
        &out.join("structure_sway"),
        &LinePlot {
            title: format!("Structure sway, {title}"),
            x_label: t_label.into(),
            y_label: run.axis("X", "length"),
            lines: vec![line(
                "X(t)",
                sway.iter().map(|&(t, x)| (t / t_unit, x)).collect(),
                0,
                false,
            )],
            note: Some(note),
            ..LinePlot::default()
        },
    )?];
    if e_s0 > 0.0 {
        let of = |f: fn(&sph_energy::records::EnergyRow) -> f64| -> Vec<(f64, f64)> {
            run.energy
                .iter()
                .map(|r| (r.t / t_unit, f(r) / e_s0))
                .collect()
        };
        files.push(plot(
            &out.join("structure_energy"),
            &LinePlot {
                title: format!("Structure energy, {title}"),
                x_label: t_label.into(),
                y_label: "E / E_s0".into(),
                lines: vec![
                    line(
                        "E_s = E_s0 + ΔE_rig",
                        of(|r| r.tank.map_or(f64::NAN, |t| t.de_rig))
                            .iter()
                            .map(|&(t, v)| (t, 1.0 + v))
                            .collect(),
                        0,
                        false,
                    ),
                    line("ΔE_D+B (liquid)", of(|r| r.de_db), 4, false),
                    line(
                        "ΔE_δ (density diffusion)",
                        of(|r| r.extras.map_or(0.0, |x| x.de_delta)),
                        6,
                        false,
                    ),
                    line("ΔE_wall", of(|r| r.de_wall), 5, false),
                ],
                note: Some(format!(
                    "E_s0 = ½ k_s X0² + ½ m_s V0² = {} {}",
                    sph_energy::text::sig(e_s0, 4),
                    run.unit("energy")
                )),
                ..LinePlot::default()
            },
        )?);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::pick;

    /// Evenly spaced frames by default (first and last among them, the quarter period added);
    /// with times, the nearest frame to each, once each, in order.
    #[test]
    fn frames_are_picked_evenly_or_at_the_times_asked() {
        let entries: Vec<(f64, String)> =
            (0..11).map(|k| (0.1 * k as f64, String::new())).collect();
        assert_eq!(pick(&entries, None, &[]), vec![0, 2, 4, 6, 8, 10]);
        assert_eq!(pick(&entries, Some(0.3), &[]), vec![0, 2, 3, 4, 6, 8, 10]);
        assert_eq!(
            pick(&entries, None, &[0.52, 0.04, 0.56, 7.0]),
            vec![0, 5, 6, 10]
        );
        assert!(pick(&[], None, &[1.0]).is_empty());
    }
}
