//! The plots of one run (`sph-energy plot RUN_DIR`, into `RUN_DIR/plots/`).

use crate::plots::{Legend, LinePlot, ScatterPlot, scatter_plot, with_suffix};
use crate::run_data::{ReportError, RunData, dec, input, line, plot};
use sph_energy::output::{read_pvd, read_vtu};
use std::path::{Path, PathBuf};

/// Vorticity snapshots of a run (t = 0, T_lin/4 and the last one), as scatter plots.
pub(crate) fn vorticity_plots(
    run: &RunData,
    out: &Path,
    prefix: &str,
) -> Result<Vec<PathBuf>, ReportError> {
    let pvd = run.dir.join("snapshots.pvd");
    let Ok(entries) = read_pvd(&pvd) else {
        return Ok(Vec::new());
    };
    let mut pick: Vec<usize> = vec![0];
    if let Some(i) = entries
        .iter()
        .position(|(t, _)| (t / run.meta.t_lin - 0.25).abs() < 1e-6)
    {
        pick.push(i);
    }
    if entries.len() > 1 {
        pick.push(entries.len() - 1);
    }
    pick.dedup();
    let mut files = Vec::new();
    for i in pick {
        let (t, file) = &entries[i];
        let path = run.dir.join(file);
        let data = read_vtu(&path).map_err(|e| input(&path, e))?;
        let (Some((_, pts)), Some((_, w))) = (data.get("Points"), data.get("vorticity")) else {
            continue;
        };
        let points: Vec<(f64, f64, f64)> = (0..w.len())
            .map(|k| (pts[3 * k], pts[3 * k + 1], w[k]))
            .collect();
        let mut mags: Vec<f64> = w.iter().map(|v| v.abs()).collect();
        mags.sort_by(f64::total_cmp);
        let vmax = mags[(0.99 * (mags.len() - 1) as f64) as usize].max(1e-12);
        let zmax = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let stem = out.join(format!("{prefix}vorticity_{i:03}"));
        scatter_plot(
            &stem,
            &ScatterPlot {
                title: format!(
                    "Vorticity, Re = {}, ε = {}, t = {:.3} T_lin",
                    run.meta.re,
                    run.meta.eps,
                    t / run.meta.t_lin
                ),
                points,
                vmax,
                x_range: (0.0, 1.0),
                y_range: (-1.0, zmax + 0.05),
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

/// Plots of one run into `RUN_DIR/plots/`: energies against the reference, the decomposition with
/// the free-surface term both ways, the residual, vorticity snapshots.
pub fn plot_run(dir: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let run = RunData::load(dir)?;
    let out = dir.join("plots");
    std::fs::create_dir_all(&out).map_err(|source| ReportError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let title = format!(
        "Re = {}, ε = {}, H/Δx = {}",
        run.meta.re, run.meta.eps, run.meta.resolution
    );
    let em_ec: Vec<(f64, f64)> = run
        .normalised(|r| r.e_m)
        .iter()
        .zip(run.normalised(|r| r.e_c))
        .map(|(a, b)| (a.0, a.1 + b.1))
        .collect();
    let mut files = vec![plot(
        &out.join("energy"),
        &LinePlot {
            title: format!("Energies, {title}"),
            x_label: "t / T_lin".into(),
            y_label: "E / E_M0".into(),
            lines: vec![
                line("E_K (SPH)", run.normalised(|r| r.e_k), 0, false),
                line("E_M + ΔE_C (SPH)", em_ec, 1, false),
                line("E_K (linear)", run.reference_series(|r| r.e_k), 0, true),
                line("E_M (linear)", run.reference_series(|r| r.e_m), 1, true),
            ],
            log10_x: false,
            legend: Legend::default(),
        },
    )?];
    files.push(plot(
        &out.join("decomposition"),
        &LinePlot {
            title: format!("Dissipation, {title}"),
            x_label: "t / T_lin".into(),
            y_label: "ΔE / E_M0".into(),
            lines: vec![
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
                    true,
                ),
                line(
                    "ΔE_ω (linear)",
                    run.reference_series(|r| r.de_omega),
                    1,
                    true,
                ),
            ],
            log10_x: false,
            legend: Legend::default(),
        },
    )?);
    files.push(plot(
        &out.join("residual"),
        &LinePlot {
            title: format!("Energy residual (IV.33), {title}"),
            x_label: "t / T_lin".into(),
            y_label: "residual".into(),
            lines: vec![
                line(
                    "(E_K + E_P + ΔE_C - ΔE_D+B - ΔE_wall)/E_M0 - 1",
                    run.scaled(|r| r.residual, 1.0),
                    0,
                    false,
                ),
                line(
                    "(E_K + E_P + E_I - ΔE_wall)/E_M0 - 1 (IV.32)",
                    run.scaled(|r| r.residual_internal, 1.0),
                    1,
                    false,
                ),
            ],
            log10_x: false,
            legend: Legend::default(),
        },
    )?);
    files.extend(vorticity_plots(&run, &out, "")?);
    Ok(files)
}
