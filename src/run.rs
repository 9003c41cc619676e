//! The run driver: case → initial particles → RK4 steps → energy diagnostics → writers.
//!
//! Output directory layout: `case.toml` (the fully resolved inputs), `energy.csv` (one row per
//! energy interval, flushed as written), `snapshots/*.vtu` with `snapshots.pvd`, `summary.json`.
//! Files other than the append-only CSV are replaced atomically.

use crate::boundary::Vec2;
use crate::cases::{Case, CaseError, Setup};
use crate::dissipation::{Convention, Diagnostics, DissipationPowers, Trapezoid};
use crate::energy::{Energies, EnergyOrigin};
use crate::integrator::{Rk4, State};
use crate::neighbours::NeighbourError;
use crate::output::{Collection, CsvSeries, PointField, atomic_write, vtu_string};
use crate::scheme::{Physics, Powers, Workspace};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;
use thiserror::Error;

/// Why a run stopped.
#[derive(Debug, Error)]
pub enum RunError {
    #[error(transparent)]
    Case(#[from] CaseError),
    #[error("step {step}, t = {t}: {source}")]
    Neighbours {
        step: u64,
        t: f64,
        source: NeighbourError,
    },
    #[error(
        "step {step}, t = {t}: particle id {id} has a non-finite {field} ({value}); the run has \
         blown up (try a smaller time step: lower time.courant_acoustic)"
    )]
    NonFinite {
        step: u64,
        t: f64,
        id: u64,
        field: &'static str,
        value: f64,
    },
    #[error("linear reference: {0}")]
    Reference(#[from] crate::analytic::RootError),
    #[error("writing {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Columns of energy.csv (the required names come first).
pub const ENERGY_COLUMNS: [&str; 17] = [
    "t",
    "E_K",
    "E_P",
    "E_C",
    "E_I",
    "dE_DB",
    "dE_wall",
    "residual",
    "E_M",
    "residual_internal",
    "dE_visc_wall",
    "dE_C_int",
    "P_DB",
    "P_C",
    "P_wall",
    "max_mach",
    "max_density_deviation",
];

/// Columns added by the dissipation decomposition (spec §7): dE_X = ∫P_X dt with the sign of
/// dE_DB; P_omega and P_FS_mls are integrated by the trapezoid rule on the energy rows;
/// dE_FS_sub = dE_DB - dE_omega (eq. IV.37 integrated).
pub const DECOMPOSITION_COLUMNS: [&str; 9] = [
    "P_omega",
    "P_FS_mls",
    "P_FS_sub",
    "dE_omega",
    "dE_FS_mls",
    "dE_FS_sub",
    "P_B_mls",
    "n_surface",
    "n_mls_flagged",
];

/// Summary of a finished run (summary.json).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Summary {
    pub name: String,
    pub status: String,
    #[serde(rename = "E_M0")]
    pub e_m0: f64,
    /// Energy that normalises the residuals (E_M0 unless it is zero).
    pub energy_scale: f64,
    pub particles: usize,
    pub steps: u64,
    pub rhs_evaluations: u64,
    pub pair_interactions: u64,
    pub mean_neighbours: f64,
    pub t_end: f64,
    pub wall_seconds: f64,
    pub threads: usize,
    pub particle_steps_per_second: f64,
    pub pair_interactions_per_second: f64,
    pub max_abs_residual: f64,
    pub max_abs_residual_internal: f64,
    pub max_mach: f64,
    pub max_density_deviation: f64,
    pub min_dt: f64,
    pub max_dt: f64,
    /// The last energy row.
    pub final_energies: EnergyRow,
    /// The dissipation decomposition at the end (absent when it was switched off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decomposition: Option<DecompositionSummary>,
}

/// Final values of the decomposition.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Default)]
pub struct DecompositionSummary {
    #[serde(rename = "dE_omega")]
    pub de_omega: f64,
    #[serde(rename = "dE_FS_mls")]
    pub de_fs_mls: f64,
    #[serde(rename = "dE_FS_sub")]
    pub de_fs_sub: f64,
    /// dE_omega / dE_DB.
    pub enstrophy_share: f64,
    /// |dE_FS_mls - dE_FS_sub| / |dE_FS_sub|.
    pub fs_mismatch: f64,
}

/// One row of the energy series, normalised by nothing (raw energies).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Default)]
pub struct EnergyRow {
    pub t: f64,
    #[serde(rename = "E_K")]
    pub e_k: f64,
    #[serde(rename = "E_P")]
    pub e_p: f64,
    #[serde(rename = "E_C")]
    pub e_c: f64,
    #[serde(rename = "E_I")]
    pub e_i: f64,
    #[serde(rename = "dE_DB")]
    pub de_db: f64,
    #[serde(rename = "dE_wall")]
    pub de_wall: f64,
    pub residual: f64,
    pub residual_internal: f64,
}

impl From<&Energies> for EnergyRow {
    fn from(e: &Energies) -> Self {
        Self {
            t: e.t,
            e_k: e.e_k,
            e_p: e.e_p,
            e_c: e.e_c,
            e_i: e.e_i,
            de_db: e.de_db,
            de_wall: e.de_wall,
            residual: e.residual,
            residual_internal: e.residual_internal,
        }
    }
}

/// Progress of a run, reported to an [`Observer`] after every step.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    pub t: f64,
    pub t_end: f64,
    pub step: u64,
    pub dt: f64,
    pub wall_seconds: f64,
    pub residual: f64,
}

/// Receives progress (the CLI draws a bar or prints log lines).
pub trait Observer {
    fn progress(&mut self, _p: &Progress) {}
}

/// An observer that does nothing.
pub struct Quiet;
impl Observer for Quiet {}

/// Where and what to write.
#[derive(Debug, Clone)]
pub struct RunConfig {
    pub out_dir: PathBuf,
    /// Write VTU snapshots (at time.snapshot_interval, plus first and last).
    pub snapshots: bool,
    /// Evaluate the dissipation decomposition (MLS, free surface) at every energy row.
    pub decomposition: bool,
}

struct Monitors {
    max_mach: f64,
    max_rho_dev: f64,
}

fn monitors(state: &State, ph: &Physics) -> Monitors {
    let mut m = Monitors {
        max_mach: 0.0,
        max_rho_dev: 0.0,
    };
    for (u, &r) in state.vel.iter().zip(&state.rho) {
        m.max_mach = m.max_mach.max((u[0] * u[0] + u[1] * u[1]).sqrt() / ph.c0);
        m.max_rho_dev = m.max_rho_dev.max(((r - ph.rho0) / ph.rho0).abs());
    }
    m
}

fn check_finite(state: &State, step: u64) -> Result<(), RunError> {
    let bad = |i: usize, field: &'static str, value: f64| RunError::NonFinite {
        step,
        t: state.t,
        id: state.id[i],
        field,
        value,
    };
    for i in 0..state.len() {
        let (p, u) = (state.pos[i], state.vel[i]);
        for v in p {
            if !v.is_finite() {
                return Err(bad(i, "position", v));
            }
        }
        for v in u {
            if !v.is_finite() {
                return Err(bad(i, "velocity", v));
            }
        }
        if !state.rho[i].is_finite() || state.rho[i] <= 0.0 {
            return Err(bad(i, "density", state.rho[i]));
        }
        if !state.e[i].is_finite() {
            return Err(bad(i, "internal energy", state.e[i]));
        }
    }
    Ok(())
}

/// Write one VTU snapshot of `state` (positions wrapped into the periodic box), with the
/// decomposition's per-particle fields when `diag` holds them for this state.
pub fn write_snapshot(
    path: &Path,
    setup: &Setup,
    state: &State,
    diag: Option<&Diagnostics>,
) -> std::io::Result<()> {
    let dom = &setup.scheme.domain;
    let ph = &setup.scheme.physics;
    let pos: Vec<Vec2> = state.pos.iter().map(|&p| dom.wrap(p)).collect();
    let p: Vec<f64> = state.rho.iter().map(|&r| ph.pressure(r)).collect();
    let mut fields = vec![
        PointField::Vector("velocity", &state.vel),
        PointField::Scalar("pressure", &p),
        PointField::Scalar("density", &state.rho),
        PointField::Scalar("internal_energy", &state.e),
        PointField::Scalar("mass", &state.mass),
        PointField::Id("id", &state.id),
    ];
    let (vort, div, lambda): (Vec<f64>, Vec<f64>, Vec<f64>);
    let (flag, normal): (Vec<u8>, Vec<Vec2>);
    if let Some(d) = diag {
        let f = &d.fields;
        vort = f.gradient.iter().map(|g| g.vorticity).collect();
        div = f.gradient.iter().map(|g| g.div).collect();
        lambda = f.surface.iter().map(|s| s.lambda).collect();
        flag = f.surface.iter().map(|s| s.is_surface() as u8).collect();
        normal = f.surface.iter().map(|s| s.normal).collect();
        fields.push(PointField::Scalar("vorticity", &vort));
        fields.push(PointField::Scalar("div_u", &div));
        fields.push(PointField::Scalar("lambda", &lambda));
        fields.push(PointField::Flag("free_surface", &flag));
        fields.push(PointField::Vector("normal", &normal));
    }
    let xml = vtu_string(&pos, &fields);
    atomic_write(path, xml.as_bytes())
}

/// Running integrals of the decomposition.
#[derive(Debug, Default, Clone, Copy)]
struct DecompositionIntegrals {
    omega: Trapezoid,
    fs_mls: Trapezoid,
}

fn energy_values(
    e: &Energies,
    p: &Powers,
    mon: &Monitors,
    dec: Option<&(DissipationPowers, f64, f64)>,
) -> Vec<f64> {
    let mut v = vec![
        e.t,
        e.e_k,
        e.e_p,
        e.e_c,
        e.e_i,
        e.de_db,
        e.de_wall,
        e.residual,
        e.e_k + e.e_p,
        e.residual_internal,
        e.de_visc_wall,
        e.de_c_int,
        p.p_db,
        p.p_c,
        p.p_wall,
        mon.max_mach,
        mon.max_rho_dev,
    ];
    if let Some((d, de_omega, de_fs_mls)) = dec {
        v.extend_from_slice(&[
            d.p_omega,
            d.p_fs_mls,
            p.p_db - d.p_omega, // eq. (IV.37)
            *de_omega,
            *de_fs_mls,
            e.de_db - de_omega,
            d.p_bulk,
            d.n_surface as f64,
            d.n_mls_flagged as f64,
        ]);
    }
    v
}

/// The linear viscous reference of a standing-wave case on the energy rows' time grid
/// (`reference.csv`: t, E_K, E_P, E_M, dE_omega, dE_FS, energies divided by E_M0): the exact mode
/// evolution (method 1) for IC-N, the Chebyshev solution (method 2) for IC-I.
pub fn write_reference(
    case: &Case,
    meta: &crate::cases::StandingWaveMeta,
    path: &Path,
) -> Result<(), RunError> {
    use crate::analytic::{InitKind, Method, reference};
    let dt = case.time.energy_interval;
    let steps = (case.time.t_end / dt + 1e-9).floor() as usize;
    let method = match meta.init {
        InitKind::NormalMode => Method::Laplace,
        InitKind::Irrotational => Method::Chebyshev,
    };
    let kh = 2.0 * std::f64::consts::PI;
    let series = reference(meta.re, kh, meta.init, method, dt, steps)?;
    series.write_csv(path).map_err(io_err(path))
}

/// Run `case` to its end time, writing into `cfg.out_dir`.
pub fn run(case: &Case, cfg: &RunConfig, obs: &mut dyn Observer) -> Result<Summary, RunError> {
    let setup = case.build()?;
    let start = Instant::now();
    let dir = &cfg.out_dir;
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let case_path = dir.join("case.toml");
    atomic_write(&case_path, case.to_toml().as_bytes()).map_err(io_err(&case_path))?;
    if let Some(meta) = &case.standing_wave {
        write_reference(case, meta, &dir.join("reference.csv"))?;
    }
    let snap_dir = dir.join("snapshots");
    if cfg.snapshots {
        std::fs::create_dir_all(&snap_dir).map_err(io_err(&snap_dir))?;
    }
    let pvd_path = dir.join("snapshots.pvd");
    let csv_path = dir.join("energy.csv");
    let mut header: Vec<&str> = ENERGY_COLUMNS.to_vec();
    if cfg.decomposition {
        header.extend_from_slice(&DECOMPOSITION_COLUMNS);
    }
    let mut csv = CsvSeries::create(&csv_path, &header).map_err(io_err(&csv_path))?;

    let scheme = &setup.scheme;
    let ph = scheme.physics;
    let mut state = setup.state.clone();
    let origin = EnergyOrigin::new(&state, &ph);
    let mut ws = Workspace::default();
    let mut rk = Rk4::default();
    let mut pvd = Collection::default();
    let t_end = case.time.t_end;
    let e_int = case.time.energy_interval;
    let s_int = case.time.snapshot_interval;
    let eps_t = 1e-12 * t_end;
    let n_energy = (t_end / e_int - 1e-9).ceil() as u64; // rows at k e_int < t_end, then t_end
    let n_snap = if s_int > 0.0 {
        (t_end / s_int - 1e-9).ceil() as u64
    } else {
        1
    };
    let energy_time = |k: u64| {
        if k >= n_energy {
            t_end
        } else {
            k as f64 * e_int
        }
    };
    let snap_time = |k: u64| {
        if k >= n_snap || s_int == 0.0 {
            t_end
        } else {
            k as f64 * s_int
        }
    };

    let snapshot = |k: u64,
                    state: &State,
                    diag: Option<&Diagnostics>,
                    pvd: &mut Collection|
     -> Result<(), RunError> {
        if !cfg.snapshots {
            return Ok(());
        }
        let name = format!("snap_{k:06}.vtu");
        let path = snap_dir.join(&name);
        write_snapshot(&path, &setup, state, diag).map_err(io_err(&path))?;
        pvd.push(state.t, format!("snapshots/{name}"));
        pvd.write(&pvd_path).map_err(io_err(&pvd_path))
    };
    let neighbour_err = |step: u64, t: f64| move |source| RunError::Neighbours { step, t, source };

    let mut diag = Diagnostics::default();
    let mut diag_t = f64::NAN; // time of the state the diagnostics hold
    let mut integrals = DecompositionIntegrals::default();
    // decomposition sample at an energy row: powers, then their trapezoid integrals
    let mut sample = |state: &State,
                      diag: &mut Diagnostics,
                      diag_t: &mut f64,
                      steps: u64|
     -> Result<Option<(DissipationPowers, f64, f64)>, RunError> {
        if !cfg.decomposition {
            return Ok(None);
        }
        let d = diag
            .evaluate(scheme, state, Convention::Standard)
            .map_err(neighbour_err(steps, state.t))?;
        *diag_t = state.t;
        let de_omega = integrals.omega.push(state.t, d.p_omega);
        let de_fs = integrals.fs_mls.push(state.t, d.p_fs_mls);
        Ok(Some((d, de_omega, de_fs)))
    };

    let mut steps = 0u64;
    let mut rhs_evals = 0u64;
    let mut pairs = 0u64;
    let mut max_res = 0.0f64;
    let mut max_res_i = 0.0f64;
    let mut max_mach = 0.0f64;
    let mut max_rho_dev = 0.0f64;
    let (mut min_dt, mut max_dt) = (f64::INFINITY, 0.0f64);
    let mut k_e = 1u64;
    let mut k_s = 1u64;
    type Pending = (Energies, Monitors, Option<(DissipationPowers, f64, f64)>);
    let dec0 = sample(&state, &mut diag, &mut diag_t, 0)?;
    let mut last_dec = dec0;
    let mut pending: Option<Pending> =
        Some((origin.energies(&state, &ph), monitors(&state, &ph), dec0));
    let mut last = origin.energies(&state, &ph);
    snapshot(0, &state, cfg.decomposition.then_some(&diag), &mut pvd)?;

    while state.t < t_end - eps_t {
        let target = energy_time(k_e).min(snap_time(k_s)).min(t_end);
        let dt_max = target - state.t;
        let info = rk
            .step(scheme, &mut ws, &mut state, &setup.control, dt_max)
            .map_err(neighbour_err(steps, state.t))?;
        steps += 1;
        rhs_evals += 4;
        pairs += info.pairs;
        min_dt = min_dt.min(info.dt);
        max_dt = max_dt.max(info.dt);
        if let Some((e, m, d)) = pending.take() {
            // the first stage of this step evaluated the powers at the row's time
            csv.row(&energy_values(&e, &info.powers, &m, d.as_ref()))
                .map_err(io_err(&csv_path))?;
        }
        check_finite(&state, steps)?;
        if (state.t - target).abs() <= eps_t.max(1e-9 * info.dt) {
            state.t = target; // land exactly on the output time
        }
        let mon = monitors(&state, &ph);
        max_mach = max_mach.max(mon.max_mach);
        max_rho_dev = max_rho_dev.max(mon.max_rho_dev);
        if state.t >= energy_time(k_e) - eps_t {
            let e = origin.energies(&state, &ph);
            max_res = max_res.max(e.residual.abs());
            max_res_i = max_res_i.max(e.residual_internal.abs());
            last = e;
            let d = sample(&state, &mut diag, &mut diag_t, steps)?;
            last_dec = d;
            pending = Some((e, mon, d));
            k_e += 1;
        }
        if state.t >= snap_time(k_s) - eps_t {
            if cfg.decomposition && diag_t != state.t {
                diag.evaluate(scheme, &state, Convention::Standard)
                    .map_err(neighbour_err(steps, state.t))?;
                diag_t = state.t;
            }
            snapshot(k_s, &state, cfg.decomposition.then_some(&diag), &mut pvd)?;
            k_s += 1;
        }
        obs.progress(&Progress {
            t: state.t,
            t_end,
            step: steps,
            dt: info.dt,
            wall_seconds: start.elapsed().as_secs_f64(),
            residual: last.residual,
        });
    }
    if let Some((e, m, d)) = pending.take() {
        // powers at the final time: one diagnostic evaluation (the state is not changed)
        let p = scheme
            .rhs(&mut ws, &state.pos, &state.vel, &state.rho, &state.mass)
            .map_err(neighbour_err(steps, state.t))?;
        csv.row(&energy_values(&e, &p, &m, d.as_ref()))
            .map_err(io_err(&csv_path))?;
    }
    let decomposition = last_dec.map(|(_, de_omega, de_fs_mls)| {
        let de_fs_sub = last.de_db - de_omega;
        DecompositionSummary {
            de_omega,
            de_fs_mls,
            de_fs_sub,
            enstrophy_share: de_omega / last.de_db,
            fs_mismatch: (de_fs_mls - de_fs_sub).abs() / de_fs_sub.abs(),
        }
    });
    let wall = start.elapsed().as_secs_f64();
    let n = state.len();
    let summary = Summary {
        name: case.name.clone(),
        status: "completed".into(),
        e_m0: origin.e_m0,
        energy_scale: origin.scale,
        particles: n,
        steps,
        rhs_evaluations: rhs_evals,
        pair_interactions: pairs,
        mean_neighbours: if rhs_evals > 0 {
            pairs as f64 / (rhs_evals as f64 * n as f64)
        } else {
            0.0
        },
        t_end: state.t,
        wall_seconds: wall,
        threads: rayon::current_num_threads(),
        particle_steps_per_second: (n as f64 * steps as f64) / wall,
        pair_interactions_per_second: pairs as f64 / wall,
        max_abs_residual: max_res,
        max_abs_residual_internal: max_res_i,
        max_mach,
        max_density_deviation: max_rho_dev,
        min_dt,
        max_dt,
        final_energies: EnergyRow::from(&last),
        decomposition,
    };
    let sum_path = dir.join("summary.json");
    atomic_write(
        &sum_path,
        serde_json::to_string_pretty(&summary)
            .expect("summary serialises")
            .as_bytes(),
    )
    .map_err(io_err(&sum_path))?;
    Ok(summary)
}
