//! The plots of one run, any case (`sph-energy plot RUN_DIR`, or `--plots` at the end of a run;
//! into `RUN_DIR/plots/`): the energy budget term by term (ΔE_δ with δ-SPH), its residuals, the gauges of probes.csv, the decomposition where
//! it was evaluated, particle pictures of a field at the snapshot times; linear theory dashed
//! where the case has one (the standing wave).

use crate::plots::{Legend, LinePlot, ScatterPlot, scatter_plot, with_suffix};
use crate::run_data::{ReportError, RunData, dec, input, line, plot};
use sph_energy::output::{read_pvd, read_vtu};
use std::path::{Path, PathBuf};

/// Most particle pictures of one run.
const MAX_PICTURES: usize = 6;

/// The snapshots to draw: the first, the last, and evenly spaced between (at most
/// [`MAX_PICTURES`]); for a standing wave the one at T_lin/4 too (the paper's Figs 2, 4).
fn pick(entries: &[(f64, String)], quarter: Option<f64>) -> Vec<usize> {
    let n = entries.len();
    if n == 0 {
        return Vec::new();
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
/// it (a symmetric scale), else the speed |u|.
pub(crate) fn particle_plots(
    run: &RunData,
    out: &Path,
    prefix: &str,
) -> Result<Vec<PathBuf>, ReportError> {
    let pvd = run.dir.join("snapshots.pvd");
    let Ok(entries) = read_pvd(&pvd) else {
        return Ok(Vec::new());
    };
    let (t_unit, t_label) = run.t_unit();
    let quarter = run.meta.as_ref().map(|m| 0.25 * m.t_lin);
    let d = &run.case.domain;
    let mut files = Vec::new();
    for i in pick(&entries, quarter) {
        let (t, file) = &entries[i];
        let path = run.dir.join(file);
        let data = read_vtu(&path).map_err(|e| input(&path, e))?;
        let Some((_, pts)) = data.get("Points") else {
            continue;
        };
        let (name, values, symmetric, label): (&str, Vec<f64>, bool, &str) =
            match (data.get("vorticity"), data.get("velocity")) {
                (Some((_, w)), _) => ("vorticity", w.to_vec(), true, "ω"),
                (None, Some((_, u))) => (
                    "speed",
                    u.chunks(3)
                        .map(|c| (c[0] * c[0] + c[1] * c[1]).sqrt())
                        .collect(),
                    false,
                    "|u|",
                ),
                _ => continue,
            };
        let points: Vec<(f64, f64, f64)> = (0..values.len())
            .map(|k| (pts[3 * k], pts[3 * k + 1], values[k]))
            .collect();
        let mut mags: Vec<f64> = values.iter().map(|v| v.abs()).collect();
        mags.sort_by(f64::total_cmp);
        let vmax = mags[(0.99 * (mags.len() - 1) as f64) as usize].max(1e-12);
        let ztop = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let stem = out.join(format!("{prefix}{name}_{i:03}"));
        let what = match &run.meta {
            Some(m) => format!("Re = {}, ε = {}", m.re, m.eps),
            None => run.case.name.clone(),
        };
        let t_text = if t_label.contains("T_lin") {
            format!("{:.3} T_lin", t / t_unit)
        } else {
            format!("{t:.4}")
        };
        scatter_plot(
            &stem,
            &ScatterPlot {
                title: format!("{} of {what}, t = {t_text}", capitalise(name)),
                points,
                vmax,
                symmetric,
                label: label.to_string(),
                x_range: (d.x[0], d.x[1]),
                y_range: (d.z[0], d.z[1].min(ztop + 0.05 * (d.z[1] - d.z[0]))),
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

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// Plots of one run into `RUN_DIR/plots/`. Returns the PNG files (each has an SVG beside it).
pub fn plot_run(dir: &Path) -> Result<Vec<PathBuf>, ReportError> {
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
    let (_, e_name) = run.energy_unit();
    let em_ec: Vec<(f64, f64)> = run
        .normalised(|r| r.e_m)
        .iter()
        .zip(run.normalised(|r| r.e_c))
        .map(|(a, b)| (a.0, a.1 + b.1))
        .collect();
    let mut budget = vec![
        line("E_K", run.normalised(|r| r.e_k), 0, false),
        line("ΔE_P", run.normalised(|r| r.e_p), 1, false),
        line("ΔE_C", run.normalised(|r| r.e_c), 2, false),
        line("E_M + ΔE_C", em_ec, 3, false),
        line("ΔE_D+B", run.normalised(|r| r.de_db), 4, false),
        line("ΔE_wall", run.normalised(|r| r.de_wall), 5, false),
    ];
    let with_delta = run.energy.iter().any(|r| r.extras.is_some());
    if with_delta {
        budget.push(line(
            "ΔE_δ",
            run.normalised(|r| r.extras.map_or(0.0, |x| x.de_delta)),
            2,
            true,
        ));
    }
    let with_tank = run.energy.iter().any(|r| r.tank.is_some());
    if with_tank {
        // a moving tank: the work of its body force (a term of the closure) and, in the lab,
        // the work the tank did on the liquid (docs/theory.md §10)
        budget.push(line(
            "ΔE_ext (body force)",
            run.normalised(|r| r.tank.map_or(0.0, |t| t.de_ext)),
            6,
            false,
        ));
        budget.push(line(
            "W_tank (lab)",
            run.normalised(|r| r.tank.map_or(0.0, |t| t.w_tank)),
            6,
            true,
        ));
    }
    if run.reference.is_some() {
        budget.push(line(
            "E_K (linear theory)",
            run.reference_series(|r| r.e_k),
            0,
            true,
        ));
        budget.push(line(
            "E_M (linear theory)",
            run.reference_series(|r| r.e_m),
            3,
            true,
        ));
    }
    let mut files = vec![plot(
        &out.join("energy"),
        &LinePlot {
            title: format!("Energy budget, {title}"),
            x_label: t_label.into(),
            y_label: format!("E / {e_name}"),
            lines: budget,
            ..LinePlot::default()
        },
    )?];
    files.push(plot(
        &out.join("residual"),
        &LinePlot {
            title: format!("Energy residual, {title}"),
            x_label: t_label.into(),
            y_label: format!("residual (per {})", energy_scale_name(&run)),
            lines: vec![
                line(
                    format!(
                        "E_K + ΔE_P + ΔE_C − ΔE_D+B − ΔE_wall{}{} − E_M0 (IV.33)",
                        if with_delta { " − ΔE_δ" } else { "" },
                        if with_tank { " − ΔE_ext" } else { "" }
                    ),
                    run.scaled(|r| r.residual, 1.0),
                    0,
                    false,
                ),
                line(
                    format!(
                        "E_K + ΔE_P + E_I − ΔE_wall{}{} − E_M0 (IV.32)",
                        if with_delta { " − ΔE_δ" } else { "" },
                        if with_tank { " − ΔE_ext" } else { "" }
                    ),
                    run.scaled(|r| r.residual_internal, 1.0),
                    1,
                    false,
                ),
            ]
            .into_iter()
            .chain(with_tank.then(|| {
                line(
                    "lab frame, with W_tank (10.5, 10.8)",
                    run.scaled(|r| r.tank.map_or(0.0, |t| t.residual_lab), 1.0),
                    2,
                    true,
                )
            }))
            .collect(),
            ..LinePlot::default()
        },
    )?);
    if run.energy.iter().any(|r| r.decomposition.is_some()) {
        let mut lines = vec![
            line("ΔE_D+B (SPH)", run.normalised(|r| r.de_db), 0, false),
            line("ΔE_ω (MLS)", run.normalised(dec!(de_omega)), 1, false),
            line(
                "ΔE_FS (MLS, IV.36)",
                run.normalised(dec!(de_fs_mls)),
                2,
                false,
            ),
            line(
                "ΔE_FS (subtraction, IV.37)",
                run.normalised(dec!(de_fs_sub)),
                3,
                false,
            ),
        ];
        if run.has_q() {
            // the second-order forms (docs/theory.md §7.3)
            lines.push(line(
                "ΔE_ω (quadratic MLS)",
                run.normalised(dec!(de_omega_q)),
                4,
                false,
            ));
            lines.push(line(
                "ΔE_FS (on the surface)",
                run.normalised(dec!(de_fs_q)),
                5,
                false,
            ));
        }
        if run.reference.is_some() {
            lines.push(line(
                "ΔE_ω (linear theory)",
                run.reference_series(|r| r.de_omega),
                1,
                true,
            ));
        }
        files.push(plot(
            &out.join("decomposition"),
            &LinePlot {
                title: format!("Dissipation, {title}"),
                x_label: t_label.into(),
                y_label: format!("ΔE / {e_name}"),
                lines,
                legend: Legend::LowerLeft,
                ..LinePlot::default()
            },
        )?);
    }
    files.extend(gauge_plot(&run, &out, &title)?);
    files.extend(particle_plots(&run, &out, "")?);
    Ok(files)
}

/// The pressure of every gauge of probes.csv against time (none without gauges).
fn gauge_plot(run: &RunData, out: &Path, title: &str) -> Result<Option<PathBuf>, ReportError> {
    let path = run.dir.join("probes.csv");
    if !path.exists() {
        return Ok(None);
    }
    let (header, rows) = sph_energy::output::read_csv(&path).map_err(|e| input(&path, e))?;
    let (t_unit, t_label) = run.t_unit();
    let lines = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.ends_with("_p"))
        .enumerate()
        .map(|(k, (c, h))| {
            let pts = rows
                .iter()
                .filter_map(|r| Some((r.first()? / t_unit, *r.get(c)?)))
                .collect();
            line(h.trim_end_matches("_p"), pts, k, false)
        })
        .collect();
    Ok(Some(plot(
        &out.join("gauges"),
        &LinePlot {
            title: format!("Gauge pressures, {title}"),
            x_label: t_label.into(),
            y_label: "p".into(),
            lines,
            ..LinePlot::default()
        },
    )?))
}

/// What the residuals are divided by.
fn energy_scale_name(run: &RunData) -> &'static str {
    match (&run.meta, run.energy.first()) {
        (Some(_), Some(r)) if r.e_k > 0.0 => "E_M0",
        _ => "energy scale",
    }
}
