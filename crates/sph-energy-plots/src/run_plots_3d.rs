//! The plots of a 3D run (`sph-energy plot RUN_DIR` on a directory whose case.toml is 3D; into
//! `RUN_DIR/plots/`): where the released potential energy goes (every ledger term that is not
//! zero), the closures' residuals, the decomposition of the viscous loss (the enstrophy term, the
//! free-surface term as the surface integral and by subtraction), a tank's structure's motion,
//! and the gauges: water heights and pressures, with a moving average beside the raw traces
//! when asked.

use crate::plots::LinePlot;
use crate::run_data::{ReportError, input, line, plot};
use crate::run_plots::moving_average;
use sph_energy::ledger::Budget;
use sph_energy::output::read_csv;
use std::path::{Path, PathBuf};

/// A CSV of the run as named columns.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> Result<Self, ReportError> {
        let (header, rows) = read_csv(path).map_err(|e| input(path, e))?;
        Ok(Self { header, rows })
    }

    /// (t, column `name`) over the rows; `None` without the column.
    fn series(&self, name: &str) -> Option<Vec<(f64, f64)>> {
        let c = self.header.iter().position(|h| h == name)?;
        Some(
            self.rows
                .iter()
                .filter_map(|r| Some((*r.first()?, *r.get(c)?)))
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect(),
        )
    }
}

fn scaled(pts: &[(f64, f64)], by: f64) -> Vec<(f64, f64)> {
    pts.iter().map(|&(t, v)| (t, v / by)).collect()
}

/// Plot the 3D run in `dir`; `filter` the width (s) of the gauges' moving average, `at` the
/// times of the particle pictures (evenly spaced snapshots without).
pub fn plot_run_3d(
    dir: &Path,
    filter: Option<f64>,
    at: &[f64],
) -> Result<Vec<PathBuf>, ReportError> {
    let energy = Table::read(&dir.join("energy.csv"))?;
    let out = dir.join("plots");
    sph_energy::output::ensure_real_dir(&out).map_err(|source| ReportError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let name = std::fs::read_to_string(dir.join("case.toml"))
        .ok()
        .and_then(|t| toml::from_str::<toml::Table>(&t).ok())
        .and_then(|t| t.get("name").and_then(|n| n.as_str()).map(String::from))
        .unwrap_or_else(|| dir.display().to_string());
    let no_col = |c: &str| input(&dir.join("energy.csv"), format!("no column {c}"));
    let released = energy.series("dE_P").ok_or_else(|| no_col("dE_P"))?;
    // the energies in units of the most potential energy released (a flow from rest)
    let e_rel = released.iter().map(|p| -p.1).fold(0.0, f64::max);
    let e_rel = if e_rel > 0.0 { e_rel } else { 1.0 };
    let note = Some(format!(
        "Energies divided by the potential energy released, {} J",
        sph_energy::text::sig(e_rel, 4)
    ));
    let mut lines = vec![line("released, −ΔE_P", scaled(&released, -e_rel), 0, false)];
    for (k, (col, label)) in [("E_K", "E_K"), ("dE_C", "ΔE_C"), ("E_I", "E_I")]
        .into_iter()
        .enumerate()
    {
        if let Some(s) = energy.series(col) {
            lines.push(line(label, scaled(&s, e_rel), k + 1, false));
        }
    }
    for (k, term) in Budget::TERMS.iter().enumerate() {
        if let Some(s) = energy.series(term.energy)
            && s.iter().any(|p| p.1 != 0.0)
        {
            let label = format!("{} ({})", term.energy, term.lost_as.replace('_', " "));
            lines.push(line(label, scaled(&s, e_rel), 4 + k, true));
        }
    }
    let mut files = vec![plot(
        &out.join("energy"),
        &LinePlot {
            title: format!("Energy budget, {name}"),
            x_label: "t (s)".into(),
            y_label: "E / released".into(),
            lines,
            note: note.clone(),
            ..LinePlot::default()
        },
    )?];
    let residuals = [
        ("residual", "mechanical (IV.33)"),
        ("residual_internal", "internal (IV.32)"),
        ("residual_lab", "lab frame (moving tank)"),
    ]
    .into_iter()
    .enumerate()
    .filter_map(|(k, (c, l))| Some(line(l, energy.series(c)?, k, false)))
    .collect();
    files.push(plot(
        &out.join("residual"),
        &LinePlot {
            title: format!("Energy residual, {name}"),
            x_label: "t (s)".into(),
            y_label: "residual (per energy exchanged)".into(),
            lines: residuals,
            ..LinePlot::default()
        },
    )?);
    let parts = [
        ("dE_DB", "ΔE_DB (the scheme's viscous loss)", false),
        ("dE_omega", "ΔE_ω (enstrophy)", false),
        ("dE_FS", "ΔE_FS (surface integral)", false),
        ("dE_FS_sub", "ΔE_FS = ΔE_DB − ΔE_ω", true),
    ]
    .into_iter()
    .enumerate()
    .filter_map(|(k, (c, l, d))| Some(line(l, scaled(&energy.series(c)?, e_rel), k, d)))
    .collect();
    files.push(plot(
        &out.join("decomposition"),
        &LinePlot {
            title: format!("Viscous loss and its decomposition, {name}"),
            x_label: "t (s)".into(),
            y_label: "ΔE / released".into(),
            lines: parts,
            note,
            ..LinePlot::default()
        },
    )?);
    if let Some(x) = energy.series("rig_x") {
        // a tank on a structure: its displacement (m, or rad for a roll rig)
        files.push(plot(
            &out.join("rig"),
            &LinePlot {
                title: format!("The structure's motion, {name}"),
                x_label: "t (s)".into(),
                y_label: "X (m) or θ (rad)".into(),
                lines: vec![line("rig", x, 0, false)],
                ..LinePlot::default()
            },
        )?);
    }
    let gauges_path = dir.join("gauges.csv");
    if gauges_path.exists() {
        let g = Table::read(&gauges_path)?;
        files.extend(gauge_plots(&g, &out, &name, filter)?);
    }
    files.extend(crate::run_pictures_3d::particle_pictures_3d(dir, &out, at)?);
    Ok(files)
}

/// heights.png (the water-height gauges, m) and pressures.png (the pressure gauges, kPa).
fn gauge_plots(
    g: &Table,
    out: &Path,
    name: &str,
    filter: Option<f64>,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = Vec::new();
    // a height gauge's name starts with H (SPHERIC 2's H1–H4); the rest but front_x are pressures
    let (heights, pressures): (Vec<&String>, Vec<&String>) = g.header[1..]
        .iter()
        .filter(|h| *h != "front_x")
        .partition(|h| h.starts_with('H'));
    for (stem, cols, by, y_label, what) in [
        ("heights", heights, 1.0, "water height (m)", "Water heights"),
        ("pressures", pressures, 1e3, "pressure (kPa)", "Pressures"),
    ] {
        if cols.is_empty() {
            continue;
        }
        let mut lines = Vec::new();
        for (k, c) in cols.iter().enumerate() {
            let raw = scaled(&g.series(c).unwrap_or_default(), by);
            match filter {
                Some(w) => {
                    lines.push(line(format!("{c} (raw)"), raw.clone(), 8, false));
                    let mean = moving_average(&raw, w);
                    let label = format!("{c} (mean over {} s)", sph_energy::text::num(w));
                    lines.push(line(label, mean, k, false));
                }
                None => lines.push(line(c.as_str(), raw, k, false)),
            }
        }
        files.push(plot(
            &out.join(stem),
            &LinePlot {
                title: format!("{what}, {name}"),
                x_label: "t (s)".into(),
                y_label: y_label.into(),
                lines,
                ..LinePlot::default()
            },
        )?);
    }
    Ok(files)
}
