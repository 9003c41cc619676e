//! The run driver: case → initial particles → RK4 steps → energy diagnostics → writers.
//!
//! Output directory layout: `case.toml` (the fully resolved inputs), `energy.csv` (one row per
//! energy interval, flushed as written), `snapshots/*.vtu` with `snapshots.pvd`, `summary.json`.
//! Files other than the append-only CSV are replaced atomically.

use crate::boundary::Domain;
use crate::case::{Action, Case, CaseError, HealthSpec, MAX_STEPS, Setup};
use crate::checkpoint::{self, CheckpointError, Decoder, Encoder, Malformed};
use crate::diagnostics::dissipation::{
    Convention, Diagnostics, DissipationPowers, Trapezoid, fs_by_subtraction,
};
use crate::diagnostics::energy::{Energies, EnergyOrigin};
use crate::integrator::Rk4;
use crate::lanes::SimdForm;
use crate::neighbours::NeighbourError;
use crate::output::{Collection, CsvSeries, PointField, atomic_write, vtu_string};
use crate::particles::State;
use crate::particles::Vec2;
use crate::scheme::{Physics, Powers, Workspace};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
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
         blown up (try a smaller time step: lower time.courant_acoustic); {kept}"
    )]
    NonFinite {
        step: u64,
        t: f64,
        id: u64,
        field: &'static str,
        value: f64,
        /// Where the last good state was kept.
        kept: String,
    },
    #[error("step {step}, t = {t}: stopped by a health check: {reason}; {kept}")]
    Stopped {
        step: u64,
        t: f64,
        reason: String,
        kept: String,
    },
    #[error(
        "interrupted after step {step} at t = {t}; checkpoint written to {checkpoint} \
         (continue with `sph-energy resume <RUN_DIR>`)"
    )]
    Interrupted {
        step: u64,
        t: f64,
        checkpoint: String,
    },
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error("cannot resume: {0}")]
    Resume(String),
    #[error(transparent)]
    App(#[from] crate::apps::AppError),
    #[error("writing {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

impl RunError {
    /// Exit status of the CLI: 3 for a run stopped by a health check (non-finite values, a limit
    /// of `[health]` with action "stop"), 130 for an interruption (SIGINT/SIGTERM, checkpoint
    /// written), 1 for anything else (bad input, I/O).
    pub fn exit_code(&self) -> u8 {
        match self {
            RunError::NonFinite { .. } | RunError::Stopped { .. } => 3,
            RunError::Interrupted { .. } => 130,
            _ => 1,
        }
    }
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
    /// Health warnings (the first of each kind, see `[health]`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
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
    /// A health warning (also recorded in summary.json).
    fn warn(&mut self, _message: &str) {}
}

/// An observer that does nothing.
pub struct Quiet;
impl Observer for Quiet {}

/// When to write a checkpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CheckpointEvery {
    /// Every this much simulated time.
    Simulated(f64),
    /// Every this many wall-clock seconds.
    Wall(f64),
}

impl std::str::FromStr for CheckpointEvery {
    type Err = String;
    /// `0.5` (simulated time, the case's units) or `90s`, `10m`, `2h` (wall clock).
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.trim();
        let (num, unit) = match s.char_indices().last() {
            Some((i, c)) if c.is_ascii_alphabetic() => (&s[..i], Some(c)),
            _ => (s, None),
        };
        let v: f64 = num.trim().parse().map_err(|_| {
            format!("`{s}`: expected a simulated time (0.5) or a wall time (90s, 10m, 2h)")
        })?;
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("`{s}`: the interval must be positive"));
        }
        match unit {
            None | Some('t') => Ok(Self::Simulated(v)),
            Some('s') => Ok(Self::Wall(v)),
            Some('m') => Ok(Self::Wall(60.0 * v)),
            Some('h') => Ok(Self::Wall(3600.0 * v)),
            Some(u) => Err(format!(
                "`{s}`: unknown unit `{u}` (none or t: simulated time; s, m, h: wall clock)"
            )),
        }
    }
}

/// Where and what to write.
#[derive(Debug, Clone)]
pub struct RunConfig {
    pub out_dir: PathBuf,
    /// Write VTU snapshots (at time.snapshot_interval, plus first and last).
    pub snapshots: bool,
    /// Evaluate the dissipation decomposition (MLS, free surface) at every energy row.
    pub decomposition: bool,
    /// Write `checkpoint.bin` at this interval (it is also written on a health stop and on an
    /// interruption).
    pub checkpoint_every: Option<CheckpointEvery>,
    /// Set (by a signal handler) to stop at the end of the current step with a checkpoint.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// The instruction-set form of the vectorised passes (results are bitwise the same).
    pub simd: SimdForm,
    /// Keep the pool's threads waiting for work through each step ([`Rk4::keep_awake`]).
    pub keep_awake: bool,
}

impl RunConfig {
    /// Snapshots and the decomposition on, no periodic checkpoint, no interruption flag.
    pub fn new(out_dir: impl Into<PathBuf>) -> Self {
        Self {
            out_dir: out_dir.into(),
            snapshots: true,
            decomposition: true,
            checkpoint_every: None,
            interrupt: None,
            simd: SimdForm::Auto,
            keep_awake: true,
        }
    }
}

/// File name of the checkpoint inside a run directory.
pub const CHECKPOINT: &str = "checkpoint.bin";
/// File name of the last good snapshot written when a run is stopped by a health check.
pub const LAST_GOOD: &str = "last_good.vtu";

#[derive(Debug, Clone, Copy, Default)]
struct Monitors {
    max_mach: f64,
    max_rho_dev: f64,
}

fn monitors(state: &State, ph: &Physics) -> Monitors {
    let mut m = Monitors::default();
    for (u, &r) in state.vel.iter().zip(&state.rho) {
        m.max_mach = m.max_mach.max((u[0] * u[0] + u[1] * u[1]).sqrt() / ph.c0);
        m.max_rho_dev = m.max_rho_dev.max(((r - ph.rho0) / ph.rho0).abs());
    }
    m
}

/// The first non-finite (or non-positive density) value of `state`: (index, field, value).
fn first_non_finite(state: &State) -> Option<(usize, &'static str, f64)> {
    for i in 0..state.len() {
        let (p, u) = (state.pos[i], state.vel[i]);
        for v in p {
            if !v.is_finite() {
                return Some((i, "position", v));
            }
        }
        for v in u {
            if !v.is_finite() {
                return Some((i, "velocity", v));
            }
        }
        if !state.rho[i].is_finite() || state.rho[i] <= 0.0 {
            return Some((i, "density", state.rho[i]));
        }
        if !state.e[i].is_finite() {
            return Some((i, "internal energy", state.e[i]));
        }
    }
    None
}

/// A crossed health limit: the kind, the worst particle and its value.
struct Violation {
    kind: usize,
    index: usize,
    value: f64,
}

const KINDS: [(&str, &str); 3] = [
    ("Mach number", "health.max_mach"),
    (
        "density deviation |ρ-ρ0|/ρ0",
        "health.max_density_deviation",
    ),
    ("position outside the box", "health.on_escape"),
];

/// The health limits of spec §4.1 / the case's `[health]` table.
fn violations(state: &State, ph: &Physics, dom: &Domain, hl: &HealthSpec) -> Vec<Violation> {
    let mut worst: [Option<(usize, f64)>; 3] = [None; 3];
    let mut note = |k: usize, i: usize, v: f64| {
        if worst[k].is_none_or(|(_, w)| v > w) {
            worst[k] = Some((i, v));
        }
    };
    for i in 0..state.len() {
        let u = state.vel[i];
        let mach = (u[0] * u[0] + u[1] * u[1]).sqrt() / ph.c0;
        if hl.on_mach != Action::Ignore && mach > hl.max_mach {
            note(0, i, mach);
        }
        let dev = ((state.rho[i] - ph.rho0) / ph.rho0).abs();
        if hl.on_density != Action::Ignore && dev > hl.max_density_deviation {
            note(1, i, dev);
        }
        if hl.on_escape != Action::Ignore {
            for a in 0..2 {
                if dom.periodic(a) {
                    continue;
                }
                let x = state.pos[i][a];
                let out = (dom.lo[a] - x).max(x - dom.hi[a]);
                if out > 0.0 {
                    note(2, i, out);
                }
            }
        }
    }
    worst
        .iter()
        .enumerate()
        .filter_map(|(kind, w)| w.map(|(index, value)| Violation { kind, index, value }))
        .collect()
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
            fs_by_subtraction(p.p_db, d.p_omega),
            *de_omega,
            *de_fs_mls,
            fs_by_subtraction(e.de_db, *de_omega),
            d.p_bulk,
            d.n_surface as f64,
            d.n_mls_flagged as f64,
        ]);
    }
    v
}

/// Decomposition sample at an energy row: the powers and their trapezoid integrals ΔE_ω, ΔE_FS.
type Dec = (DissipationPowers, f64, f64);

/// An energy row waiting for the powers of the next step's first stage (evaluated at its time).
#[derive(Debug, Clone, Copy)]
struct Pending {
    e: Energies,
    m: Monitors,
    d: Option<Dec>,
}

/// Everything of a run besides the particles that a checkpoint holds to continue bit for bit.
#[derive(Debug, Clone)]
struct Book {
    steps: u64,
    rhs_evals: u64,
    pairs: u64,
    max_res: f64,
    max_res_i: f64,
    max_mach: f64,
    max_rho_dev: f64,
    min_dt: f64,
    max_dt: f64,
    /// Index of the next energy row and of the next snapshot.
    k_e: u64,
    k_s: u64,
    pending: Option<Pending>,
    last: Energies,
    last_dec: Option<Dec>,
    integrals: DecompositionIntegrals,
    pvd: Collection,
    /// Length of energy.csv (all rows flushed).
    csv_bytes: u64,
    /// Wall seconds spent before this process (earlier sessions of a resumed run).
    wall: f64,
    warnings: Vec<String>,
    warned: [bool; 3],
}

impl Default for Book {
    fn default() -> Self {
        Self {
            steps: 0,
            rhs_evals: 0,
            pairs: 0,
            max_res: 0.0,
            max_res_i: 0.0,
            max_mach: 0.0,
            max_rho_dev: 0.0,
            min_dt: f64::INFINITY,
            max_dt: 0.0,
            k_e: 1,
            k_s: 1,
            pending: None,
            last: Energies::default(),
            last_dec: None,
            integrals: DecompositionIntegrals::default(),
            pvd: Collection::default(),
            csv_bytes: 0,
            wall: 0.0,
            warnings: Vec::new(),
            warned: [false; 3],
        }
    }
}

fn put_energies(w: &mut Encoder, e: &Energies) {
    for v in [
        e.t,
        e.e_k,
        e.e_p,
        e.e_c,
        e.e_i,
        e.de_db,
        e.de_visc_wall,
        e.de_wall,
        e.de_c_int,
        e.residual,
        e.residual_internal,
    ] {
        w.f64(v);
    }
}

fn get_energies(r: &mut Decoder) -> Result<Energies, Malformed> {
    let mut v = [0.0; 11];
    for x in &mut v {
        *x = r.f64("energies")?;
    }
    Ok(Energies {
        t: v[0],
        e_k: v[1],
        e_p: v[2],
        e_c: v[3],
        e_i: v[4],
        de_db: v[5],
        de_visc_wall: v[6],
        de_wall: v[7],
        de_c_int: v[8],
        residual: v[9],
        residual_internal: v[10],
    })
}

fn put_dec(w: &mut Encoder, d: &Option<Dec>) {
    w.bool(d.is_some());
    let (p, a, b) = d.unwrap_or_default();
    for v in [p.p_omega, p.p_fs_mls, p.p_bulk, a, b] {
        w.f64(v);
    }
    w.u64(p.n_surface as u64);
    w.u64(p.n_mls_flagged as u64);
}

fn get_dec(r: &mut Decoder) -> Result<Option<Dec>, Malformed> {
    let some = r.bool("decomposition flag")?;
    let mut v = [0.0; 5];
    for x in &mut v {
        *x = r.f64("decomposition")?;
    }
    let p = DissipationPowers {
        p_omega: v[0],
        p_fs_mls: v[1],
        p_bulk: v[2],
        n_surface: r.u64("decomposition")? as usize,
        n_mls_flagged: r.u64("decomposition")? as usize,
    };
    Ok(some.then_some((p, v[3], v[4])))
}

impl Book {
    fn encode(&self, w: &mut Encoder) {
        for v in [self.steps, self.rhs_evals, self.pairs, self.k_e, self.k_s] {
            w.u64(v);
        }
        for v in [
            self.max_res,
            self.max_res_i,
            self.max_mach,
            self.max_rho_dev,
            self.min_dt,
            self.max_dt,
            self.wall,
        ] {
            w.f64(v);
        }
        w.bool(self.pending.is_some());
        if let Some(p) = &self.pending {
            put_energies(w, &p.e);
            w.f64(p.m.max_mach);
            w.f64(p.m.max_rho_dev);
            put_dec(w, &p.d);
        }
        put_energies(w, &self.last);
        put_dec(w, &self.last_dec);
        for t in [&self.integrals.omega, &self.integrals.fs_mls] {
            w.opt_f64_pair(t.last);
            w.f64(t.integral);
        }
        w.u64(self.pvd.entries().len() as u64);
        for (t, f) in self.pvd.entries() {
            w.f64(*t);
            w.str(f);
        }
        w.u64(self.csv_bytes);
        w.u64(self.warnings.len() as u64);
        for s in &self.warnings {
            w.str(s);
        }
        for b in self.warned {
            w.bool(b);
        }
    }

    fn decode(r: &mut Decoder) -> Result<Self, Malformed> {
        let mut b = Book {
            steps: r.u64("steps")?,
            rhs_evals: r.u64("counters")?,
            pairs: r.u64("counters")?,
            k_e: r.u64("counters")?,
            k_s: r.u64("counters")?,
            max_res: r.f64("maxima")?,
            max_res_i: r.f64("maxima")?,
            max_mach: r.f64("maxima")?,
            max_rho_dev: r.f64("maxima")?,
            min_dt: r.f64("maxima")?,
            max_dt: r.f64("maxima")?,
            wall: r.f64("wall time")?,
            ..Book::default()
        };
        if r.bool("pending flag")? {
            let e = get_energies(r)?;
            let m = Monitors {
                max_mach: r.f64("monitors")?,
                max_rho_dev: r.f64("monitors")?,
            };
            let d = get_dec(r)?;
            b.pending = Some(Pending { e, m, d });
        }
        b.last = get_energies(r)?;
        b.last_dec = get_dec(r)?;
        for k in 0..2 {
            let t = Trapezoid {
                last: r.opt_f64_pair("integrals")?,
                integral: r.f64("integrals")?,
            };
            if k == 0 {
                b.integrals.omega = t;
            } else {
                b.integrals.fs_mls = t;
            }
        }
        let n = r.u64("snapshot list")?;
        let mut entries = Vec::new();
        for _ in 0..n {
            entries.push((r.f64("snapshot list")?, r.str("snapshot list")?));
        }
        b.pvd = Collection::from_entries(entries);
        b.csv_bytes = r.u64("energy.csv length")?;
        let n = r.u64("warnings")?;
        for _ in 0..n {
            b.warnings.push(r.str("warnings")?);
        }
        for k in 0..3 {
            b.warned[k] = r.bool("warning flags")?;
        }
        Ok(b)
    }
}

fn header(decomposition: bool) -> Vec<&'static str> {
    let mut h: Vec<&str> = ENERGY_COLUMNS.to_vec();
    if decomposition {
        h.extend_from_slice(&DECOMPOSITION_COLUMNS);
    }
    h
}

/// The run in progress: the state, its bookkeeping and the open outputs.
struct Driver<'c> {
    case: Case,
    cfg: &'c RunConfig,
    setup: Setup,
    state: State,
    /// The state before the current step (the last good state if the step goes bad).
    prev: State,
    origin: EnergyOrigin,
    ws: Workspace,
    rk: Rk4,
    diag: Diagnostics,
    /// Time of the state the diagnostics hold.
    diag_t: f64,
    csv: CsvSeries,
    book: Book,
    started: Instant,
    last_checkpoint: Instant,
    next_checkpoint_t: f64,
}

impl<'c> Driver<'c> {
    fn dir(&self) -> &Path {
        &self.cfg.out_dir
    }

    fn t_end(&self) -> f64 {
        self.case.time.t_end
    }

    fn eps_t(&self) -> f64 {
        1e-12 * self.t_end()
    }

    /// Time of energy row k: k Δt_E below t_end, then t_end.
    fn energy_time(&self, k: u64) -> f64 {
        let (t_end, e_int) = (self.t_end(), self.case.time.energy_interval);
        let n = (t_end / e_int - 1e-9).ceil() as u64;
        if k >= n { t_end } else { k as f64 * e_int }
    }

    fn snap_time(&self, k: u64) -> f64 {
        let (t_end, s_int) = (self.t_end(), self.case.time.snapshot_interval);
        if s_int == 0.0 {
            return t_end;
        }
        let n = (t_end / s_int - 1e-9).ceil() as u64;
        if k >= n { t_end } else { k as f64 * s_int }
    }

    fn next_checkpoint_after(&self, t: f64) -> f64 {
        match self.cfg.checkpoint_every {
            Some(CheckpointEvery::Simulated(dt)) => ((t / dt + 1e-9).floor() + 1.0) * dt,
            _ => f64::INFINITY,
        }
    }

    /// The driver of `case` at `state` with its books; the energy origin is the initial state,
    /// rebuilt exactly from the case (also on resume).
    fn assemble(
        case: Case,
        cfg: &'c RunConfig,
        setup: Setup,
        state: State,
        csv: CsvSeries,
        book: Book,
    ) -> Self {
        let mut setup = setup;
        setup.scheme.simd = cfg.simd;
        let origin = EnergyOrigin::new(&setup.state, &setup.scheme.physics);
        let mut d = Driver {
            case,
            cfg,
            prev: state.clone(),
            state,
            setup,
            origin,
            ws: Workspace::default(),
            rk: Rk4::new(cfg.keep_awake),
            diag: Diagnostics::default(),
            diag_t: f64::NAN,
            csv,
            book,
            started: Instant::now(),
            last_checkpoint: Instant::now(),
            next_checkpoint_t: f64::INFINITY,
        };
        d.next_checkpoint_t = d.next_checkpoint_after(d.state.t);
        d
    }

    /// A new run: write case.toml, reference.csv, the CSV header and snapshot 0.
    fn fresh(case: &Case, cfg: &'c RunConfig) -> Result<Self, RunError> {
        let setup = case.build()?;
        let dir = &cfg.out_dir;
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let case_path = dir.join("case.toml");
        atomic_write(&case_path, case.to_toml().as_bytes()).map_err(io_err(&case_path))?;
        if let Some(app) = crate::apps::app_of(case) {
            app.on_start(case, dir)?;
        }
        if cfg.snapshots {
            let snap_dir = dir.join("snapshots");
            std::fs::create_dir_all(&snap_dir).map_err(io_err(&snap_dir))?;
        }
        let csv_path = dir.join("energy.csv");
        let csv =
            CsvSeries::create(&csv_path, &header(cfg.decomposition)).map_err(io_err(&csv_path))?;
        let state = setup.state.clone();
        let mut d = Driver::assemble(case.clone(), cfg, setup, state, csv, Book::default());
        let ph = d.setup.scheme.physics;
        let dec0 = d.sample()?;
        d.book.last_dec = dec0;
        d.book.last = d.origin.energies(&d.state, &ph);
        d.book.pending = Some(Pending {
            e: d.book.last,
            m: monitors(&d.state, &ph),
            d: dec0,
        });
        d.snapshot(0)?;
        Ok(d)
    }

    /// Continue the run of `dir` from its checkpoint.
    fn resume(dir: &Path, cfg: &'c RunConfig) -> Result<Self, RunError> {
        let ck_path = dir.join(CHECKPOINT);
        let Saved {
            case_text,
            snapshots,
            decomposition,
            state,
            book,
        } = Saved::read(&ck_path)?;
        if snapshots != cfg.snapshots || decomposition != cfg.decomposition {
            return Err(RunError::Resume(format!(
                "the checkpoint was written with snapshots = {snapshots}, decomposition = \
                 {decomposition}; resume with the same options"
            )));
        }
        let case = Case::from_toml(&case_text)?;
        let case_path = dir.join("case.toml");
        let on_disk = Case::from_file(&case_path)?;
        if on_disk != case {
            return Err(RunError::Resume(format!(
                "{} differs from the case the checkpoint was written for; a changed case is a \
                 new run",
                case_path.display()
            )));
        }
        let setup = case.build()?;
        if setup.state.len() != state.len() || setup.state.mass != state.mass {
            return Err(RunError::Resume(format!(
                "{}: the checkpoint's particles do not belong to this case",
                ck_path.display()
            )));
        }
        let csv_path = dir.join("energy.csv");
        let csv = CsvSeries::resume(&csv_path, &header(decomposition), book.csv_bytes)
            .map_err(io_err(&csv_path))?;
        if snapshots {
            let snap_dir = dir.join("snapshots");
            std::fs::create_dir_all(&snap_dir).map_err(io_err(&snap_dir))?;
            let pvd_path = dir.join("snapshots.pvd");
            book.pvd.write(&pvd_path).map_err(io_err(&pvd_path))?;
        }
        let d = Driver::assemble(case, cfg, setup, state, csv, book);
        Ok(d)
    }

    /// Write `state` with the current bookkeeping as the checkpoint.
    fn write_checkpoint(&self, state: &State) -> Result<PathBuf, RunError> {
        let mut w = Encoder::default();
        w.str(&self.case.to_toml());
        w.bool(self.cfg.snapshots);
        w.bool(self.cfg.decomposition);
        w.state(state);
        let mut book = self.book.clone();
        book.wall += self.started.elapsed().as_secs_f64();
        book.csv_bytes = self.csv.bytes();
        book.encode(&mut w);
        let path = self.dir().join(CHECKPOINT);
        checkpoint::write(&path, &w.bytes).map_err(io_err(&path))?;
        Ok(path)
    }

    fn sample(&mut self) -> Result<Option<Dec>, RunError> {
        if !self.cfg.decomposition {
            return Ok(None);
        }
        let (steps, t) = (self.book.steps, self.state.t);
        let d = self
            .diag
            .evaluate(&self.setup.scheme, &self.state, Convention::Standard)
            .map_err(|source| RunError::Neighbours {
                step: steps,
                t,
                source,
            })?;
        self.diag_t = t;
        let de_omega = self.book.integrals.omega.push(t, d.p_omega);
        let de_fs = self.book.integrals.fs_mls.push(t, d.p_fs_mls);
        Ok(Some((d, de_omega, de_fs)))
    }

    fn snapshot(&mut self, k: u64) -> Result<(), RunError> {
        if !self.cfg.snapshots {
            return Ok(());
        }
        if self.cfg.decomposition && self.diag_t != self.state.t {
            let (steps, t) = (self.book.steps, self.state.t);
            self.diag
                .evaluate(&self.setup.scheme, &self.state, Convention::Standard)
                .map_err(|source| RunError::Neighbours {
                    step: steps,
                    t,
                    source,
                })?;
            self.diag_t = t;
        }
        let name = format!("snap_{k:06}.vtu");
        let path = self.dir().join("snapshots").join(&name);
        let diag = self.cfg.decomposition.then_some(&self.diag);
        write_snapshot(&path, &self.setup, &self.state, diag).map_err(io_err(&path))?;
        self.book
            .pvd
            .push(self.state.t, format!("snapshots/{name}"));
        let pvd_path = self.dir().join("snapshots.pvd");
        self.book.pvd.write(&pvd_path).map_err(io_err(&pvd_path))
    }

    /// The step went bad: go back to the last good state, keep it as a snapshot and a
    /// checkpoint, and describe where they are.
    fn keep_last_good(&mut self) -> String {
        std::mem::swap(&mut self.state, &mut self.prev);
        let mut kept = Vec::new();
        let snap_dir = self.dir().join("snapshots");
        let snap = snap_dir.join(LAST_GOOD);
        let diag_ok = self.cfg.decomposition
            && self
                .diag
                .evaluate(&self.setup.scheme, &self.state, Convention::Standard)
                .is_ok();
        let written = std::fs::create_dir_all(&snap_dir).and_then(|_| {
            write_snapshot(
                &snap,
                &self.setup,
                &self.state,
                diag_ok.then_some(&self.diag),
            )
        });
        match written {
            Ok(()) => kept.push(snap.display().to_string()),
            Err(e) => kept.push(format!("(snapshot not written: {e})")),
        }
        match self.write_checkpoint(&self.state) {
            Ok(p) => kept.push(p.display().to_string()),
            Err(e) => kept.push(format!("(checkpoint not written: {e})")),
        }
        format!(
            "last good state (step {}, t = {}) kept in {}",
            self.book.steps,
            self.state.t,
            kept.join(" and ")
        )
    }

    /// One RK4 step with its health checks and outputs.
    fn step(&mut self, obs: &mut dyn Observer) -> Result<(), RunError> {
        let eps_t = self.eps_t();
        let target = self
            .energy_time(self.book.k_e)
            .min(self.snap_time(self.book.k_s))
            .min(self.t_end());
        let dt_max = target - self.state.t;
        self.prev.clone_from(&self.state);
        let step_no = self.book.steps + 1;
        let result = self.rk.step(
            &self.setup.scheme,
            &mut self.ws,
            &mut self.state,
            &self.setup.control,
            dt_max,
        );
        let info = match result {
            Ok(info) => info,
            Err(source) => {
                let t = self.prev.t;
                let kept = self.keep_last_good();
                return Err(RunError::Stopped {
                    step: step_no,
                    t,
                    reason: source.to_string(),
                    kept,
                });
            }
        };
        // health: never carry on from (or write) a state that is not finite
        if let Some((i, field, value)) = first_non_finite(&self.state) {
            let (t, id) = (self.state.t, self.state.id[i]);
            let kept = self.keep_last_good();
            return Err(RunError::NonFinite {
                step: step_no,
                t,
                id,
                field,
                value,
                kept,
            });
        }
        let floor = self.t_end() / MAX_STEPS;
        if info.dt < floor {
            let t = self.state.t;
            let kept = self.keep_last_good();
            return Err(RunError::Stopped {
                step: step_no,
                t,
                reason: format!(
                    "the time step collapsed to {:e}, below the floor t_end/{MAX_STEPS:e} = \
                     {floor:e} (max|a| = {:e})",
                    info.dt, info.powers.max_acc
                ),
                kept,
            });
        }
        let ph = self.setup.scheme.physics;
        let hl = self.case.health;
        for v in violations(&self.state, &ph, &self.setup.scheme.domain, &hl) {
            let (what, key) = KINDS[v.kind];
            let (action, limit) = match v.kind {
                0 => (hl.on_mach, format!("{key} = {}", hl.max_mach)),
                1 => (
                    hl.on_density,
                    format!("{key} = {}", hl.max_density_deviation),
                ),
                _ => (hl.on_escape, format!("the box (set {key})")),
            };
            let msg = format!(
                "step {step_no}, t = {}: particle id {} has {what} {:.6e}, beyond {limit}",
                self.state.t, self.state.id[v.index], v.value
            );
            match action {
                Action::Ignore => {}
                Action::Warn => {
                    if !self.book.warned[v.kind] {
                        self.book.warned[v.kind] = true;
                        obs.warn(&format!("{msg} (warned once per kind)"));
                        self.book.warnings.push(msg);
                    }
                }
                Action::Stop => {
                    let t = self.state.t;
                    let kept = self.keep_last_good();
                    return Err(RunError::Stopped {
                        step: step_no,
                        t,
                        reason: format!(
                            "particle id {} has {what} {:.6e}, beyond {limit}",
                            self.prev.id[v.index], v.value
                        ),
                        kept,
                    });
                }
            }
        }
        // the step is good: book it
        let b = &mut self.book;
        b.steps = step_no;
        b.rhs_evals += 4;
        b.pairs += info.pairs;
        b.min_dt = b.min_dt.min(info.dt);
        b.max_dt = b.max_dt.max(info.dt);
        let csv_path = self.cfg.out_dir.join("energy.csv");
        if let Some(p) = b.pending.take() {
            // the first stage of this step evaluated the powers at the row's time
            self.csv
                .row(&energy_values(&p.e, &info.powers, &p.m, p.d.as_ref()))
                .map_err(io_err(&csv_path))?;
        }
        if (self.state.t - target).abs() <= eps_t.max(1e-9 * info.dt) {
            self.state.t = target; // land exactly on the output time
        }
        let mon = monitors(&self.state, &ph);
        let b = &mut self.book;
        b.max_mach = b.max_mach.max(mon.max_mach);
        b.max_rho_dev = b.max_rho_dev.max(mon.max_rho_dev);
        if self.state.t >= self.energy_time(self.book.k_e) - eps_t {
            let e = self.origin.energies(&self.state, &ph);
            let d = self.sample()?;
            let b = &mut self.book;
            b.max_res = b.max_res.max(e.residual.abs());
            b.max_res_i = b.max_res_i.max(e.residual_internal.abs());
            b.last = e;
            b.last_dec = d;
            b.pending = Some(Pending { e, m: mon, d });
            b.k_e += 1;
        }
        if self.state.t >= self.snap_time(self.book.k_s) - eps_t {
            self.snapshot(self.book.k_s)?;
            self.book.k_s += 1;
        }
        obs.progress(&Progress {
            t: self.state.t,
            t_end: self.t_end(),
            step: step_no,
            dt: info.dt,
            wall_seconds: self.book.wall + self.started.elapsed().as_secs_f64(),
            residual: self.book.last.residual,
        });
        Ok(())
    }

    /// Periodic checkpoints and the interruption flag, between steps.
    fn between_steps(&mut self) -> Result<(), RunError> {
        let due = match self.cfg.checkpoint_every {
            Some(CheckpointEvery::Simulated(_)) => {
                self.state.t >= self.next_checkpoint_t - self.eps_t()
            }
            Some(CheckpointEvery::Wall(s)) => self.last_checkpoint.elapsed().as_secs_f64() >= s,
            None => false,
        };
        if due && self.state.t < self.t_end() - self.eps_t() {
            self.write_checkpoint(&self.state)?;
            self.last_checkpoint = Instant::now();
            self.next_checkpoint_t = self.next_checkpoint_after(self.state.t);
        }
        if let Some(flag) = &self.cfg.interrupt
            && flag.load(Ordering::SeqCst)
        {
            let path = self.write_checkpoint(&self.state)?;
            return Err(RunError::Interrupted {
                step: self.book.steps,
                t: self.state.t,
                checkpoint: path.display().to_string(),
            });
        }
        Ok(())
    }

    fn run(&mut self, obs: &mut dyn Observer) -> Result<(), RunError> {
        while self.state.t < self.t_end() - self.eps_t() {
            self.step(obs)?;
            self.between_steps()?;
        }
        Ok(())
    }

    /// The last row and summary.json.
    fn finish(mut self) -> Result<Summary, RunError> {
        let csv_path = self.dir().join("energy.csv");
        if let Some(p) = self.book.pending.take() {
            // powers at the final time: one diagnostic evaluation (the state is not changed)
            let s = &self.state;
            let pw = self
                .setup
                .scheme
                .rhs(&mut self.ws, &s.pos, &s.vel, &s.rho, &s.mass)
                .map_err(|source| RunError::Neighbours {
                    step: self.book.steps,
                    t: s.t,
                    source,
                })?;
            self.csv
                .row(&energy_values(&p.e, &pw, &p.m, p.d.as_ref()))
                .map_err(io_err(&csv_path))?;
        }
        let b = &self.book;
        let last = b.last;
        let decomposition = b.last_dec.map(|(_, de_omega, de_fs_mls)| {
            let de_fs_sub = fs_by_subtraction(last.de_db, de_omega);
            DecompositionSummary {
                de_omega,
                de_fs_mls,
                de_fs_sub,
                enstrophy_share: de_omega / last.de_db,
                fs_mismatch: (de_fs_mls - de_fs_sub).abs() / de_fs_sub.abs(),
            }
        });
        let wall = b.wall + self.started.elapsed().as_secs_f64();
        let n = self.state.len();
        let summary = Summary {
            name: self.case.name.clone(),
            status: "completed".into(),
            e_m0: self.origin.e_m0,
            energy_scale: self.origin.scale,
            particles: n,
            steps: b.steps,
            rhs_evaluations: b.rhs_evals,
            pair_interactions: b.pairs,
            mean_neighbours: if b.rhs_evals > 0 {
                b.pairs as f64 / (b.rhs_evals as f64 * n as f64)
            } else {
                0.0
            },
            t_end: self.state.t,
            wall_seconds: wall,
            threads: rayon::current_num_threads(),
            particle_steps_per_second: (n as f64 * b.steps as f64) / wall,
            pair_interactions_per_second: b.pairs as f64 / wall,
            max_abs_residual: b.max_res,
            max_abs_residual_internal: b.max_res_i,
            max_mach: b.max_mach,
            max_density_deviation: b.max_rho_dev,
            min_dt: b.min_dt,
            max_dt: b.max_dt,
            final_energies: EnergyRow::from(&last),
            decomposition,
            warnings: b.warnings.clone(),
        };
        let sum_path = self.dir().join("summary.json");
        atomic_write(
            &sum_path,
            serde_json::to_string_pretty(&summary)
                .expect("summary serialises")
                .as_bytes(),
        )
        .map_err(io_err(&sum_path))?;
        Ok(summary)
    }
}

/// Run `case` to its end time, writing into `cfg.out_dir`.
pub fn run(case: &Case, cfg: &RunConfig, obs: &mut dyn Observer) -> Result<Summary, RunError> {
    let mut d = Driver::fresh(case, cfg)?;
    d.run(obs)?;
    d.finish()
}

/// Continue the run in `dir` from its `checkpoint.bin` to the case's end time. `cfg.snapshots`
/// and `cfg.decomposition` must be those of the original run (the checkpoint records them; see
/// [`checkpoint_options`]). The particles, the rows of energy.csv and summary.json (but for its
/// wall-clock figures) are bitwise those of an uninterrupted run.
pub fn resume(dir: &Path, cfg: &RunConfig, obs: &mut dyn Observer) -> Result<Summary, RunError> {
    let mut d = Driver::resume(dir, cfg)?;
    d.run(obs)?;
    d.finish()
}

/// What a checkpoint records: (time, step, snapshots, decomposition).
pub fn checkpoint_options(dir: &Path) -> Result<(f64, u64, bool, bool), RunError> {
    let s = Saved::read(&dir.join(CHECKPOINT))?;
    Ok((s.state.t, s.book.steps, s.snapshots, s.decomposition))
}

/// The decoded payload of a checkpoint (layout written by `Driver::write_checkpoint`).
struct Saved {
    case_text: String,
    snapshots: bool,
    decomposition: bool,
    state: State,
    book: Book,
}

impl Saved {
    fn read(path: &Path) -> Result<Self, RunError> {
        let payload = checkpoint::read(path)?;
        let malformed = |m: Malformed| {
            RunError::Checkpoint(CheckpointError::Malformed {
                path: path.display().to_string(),
                what: m.0,
            })
        };
        let mut r = Decoder::new(&payload);
        let saved = Saved {
            case_text: r.str("case").map_err(malformed)?,
            snapshots: r.bool("options").map_err(malformed)?,
            decomposition: r.bool("options").map_err(malformed)?,
            state: r.state().map_err(malformed)?,
            book: Book::decode(&mut r).map_err(malformed)?,
        };
        r.finish().map_err(malformed)?;
        Ok(saved)
    }
}
