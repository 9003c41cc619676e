//! Post-processing: recompute the dissipation decomposition from the VTU snapshots of a finished
//! run (`sph-energy analyse DIR`), without re-running it.
//!
//! For every snapshot of `DIR/snapshots.pvd` the state (positions, velocities, densities, masses)
//! is read back, P_{D+B}^SPH is evaluated with the scheme of `DIR/case.toml`, and P_ω^MLS and
//! P_FS^MLS with the diagnostics. Powers are integrated over the snapshot times by the trapezoid
//! rule. dE_DB is the run's own RK4 integral from `energy.csv` when it has a row at the snapshot
//! time, else the trapezoid of the snapshot P_DB; dE_FS_sub = dE_DB - dE_omega (eq. IV.37).

pub mod three_d;

use crate::case::Case;
use crate::diagnostics::Diagnostics;
use crate::diagnostics::dissipation::{Convention, DecompositionIntegrals, Trapezoid};
use crate::ledger::Budget;
use crate::output::{atomic_write, read_pvd, read_vtu};
use crate::particles::State;
use crate::records::{ANALYSE_COLUMNS, AnalyseRow, DecompositionRow, EnergyRow};
use crate::run::RunError;
use crate::scheme::Workspace;
use std::fmt::Write as _;
use std::path::Path;

pub(crate) fn read_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Read {
        path: path.display().to_string(),
        source,
    }
}

pub(crate) fn field<'a>(
    data: &'a crate::output::VtuData,
    name: &str,
    comps: usize,
    path: &Path,
) -> Result<&'a [f64], RunError> {
    match data.get(name) {
        Some((c, v)) if c == comps || (comps == 2 && c == 3) => Ok(v),
        _ => Err(RunError::Read {
            path: path.display().to_string(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("snapshot lacks the point array `{name}`"),
            ),
        }),
    }
}

/// Recompute the decomposition of the run in `dir`; writes `dir/decomposition.csv` and returns its
/// rows.
/// What `analyse` found: the rows of decomposition.csv, and whether the run had finished (a
/// stopped or interrupted run is analysed up to its last snapshot).
pub struct Analysis {
    pub rows: Vec<AnalyseRow>,
    pub completed: bool,
}

pub fn analyse(dir: &Path) -> Result<Analysis, RunError> {
    let case = Case::from_file(&dir.join("case.toml"))?;
    let setup = case.build()?;
    let scheme = &setup.scheme;
    let pvd_path = dir.join("snapshots.pvd");
    let entries = read_pvd(&pvd_path).map_err(read_err(&pvd_path))?;
    // the run's own ΔE_DB at its energy rows, if present
    // (a damaged file is an error, not a silent fallback to the snapshots' quadrature)
    let energy_path = dir.join("energy.csv");
    let energy = match EnergyRow::read(&energy_path) {
        Ok(rows) => Some(rows),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(read_err(&energy_path)(e)),
    };
    let run_de_db = |t: f64| -> Option<f64> {
        energy
            .as_ref()?
            .iter()
            .find(|r| (r.t - t).abs() <= 1e-9 * t.abs().max(1.0))
            .map(|r| r.de_db)
    };
    let mut ws = Workspace::default();
    let mut diag = Diagnostics::default();
    let mut integrals = DecompositionIntegrals::default();
    // the snapshots' own quadrature of P_DB, where energy.csv does not have the time
    let mut db = Trapezoid::default();
    let mut rows = Vec::new();
    for (t, file) in entries {
        let path = dir.join(&file);
        let data = read_vtu(&path).map_err(read_err(&path))?;
        let pts = field(&data, "Points", 3, &path)?;
        let vel = field(&data, "velocity", 2, &path)?;
        let rho = field(&data, "density", 1, &path)?.to_vec();
        let mass = field(&data, "mass", 1, &path)?.to_vec();
        let n = rho.len();
        let state = State {
            pos: (0..n).map(|i| [pts[3 * i], pts[3 * i + 1]]).collect(),
            vel: (0..n).map(|i| [vel[3 * i], vel[3 * i + 1]]).collect(),
            rho,
            e: vec![0.0; n],
            mass,
            id: (0..n as u64).collect(),
            t,
            acc: Budget::default(),
            rig: Default::default(),
        };
        let err = |source| RunError::Neighbours { step: 0, t, source };
        let p = scheme
            .rhs(&mut ws, &state.pos, &state.vel, &state.rho, &state.mass)
            .map_err(err)?;
        let d = diag
            .evaluate(scheme, &state, Convention::Standard)
            .map_err(err)?;
        let sample = integrals.push(t, d);
        let p_db = p.budget.db;
        let trapezoid = db.push(t, p_db);
        let de_db = run_de_db(t).unwrap_or(trapezoid);
        rows.push(AnalyseRow {
            t,
            p_db,
            de_db,
            dec: DecompositionRow::new(p_db, de_db, &sample),
        });
    }
    let names: Vec<&str> = ANALYSE_COLUMNS.iter().map(|c| c.name).collect();
    let mut text = names.join(",");
    text.push('\n');
    for r in &rows {
        let line: Vec<String> = ANALYSE_COLUMNS.iter().map(|c| c.cell(r)).collect();
        let _ = writeln!(text, "{}", line.join(","));
    }
    let out = dir.join("decomposition.csv");
    atomic_write(&out, text.as_bytes()).map_err(crate::run::io_err(&out))?;
    let completed = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<crate::records::Summary>(&t).ok())
        .is_some_and(|s| s.status == "completed");
    Ok(Analysis { rows, completed })
}
