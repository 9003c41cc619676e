//! The run loop: one RK4 step at a time with its health checks, the energy rows, snapshots and
//! checkpoints, and the summary at the end.

use super::book::{Book, Pending, Saved};
use super::dir::DirLock;
use super::gauges::Gauges;
use super::health::{monitors, settling_time};
use super::rows::{decomposition_summary, energy_row};
use super::{CHECKPOINT, CheckpointEvery, Observer, RunConfig, RunError, io_err};
use crate::case::{Case, Setup};
use crate::diagnostics::Diagnostics;
use crate::diagnostics::energy::{Energies, EnergyOrigin, EnergyScale};
use crate::integrator::Rk4;
use crate::neighbours::CellList;
use crate::output::{CsvSeries, atomic_write};
use crate::particles::State;
use crate::records::{EnergyRow, FinalEnergies, Losses, Summary};
use crate::scheme::Workspace;
use std::path::Path;
use std::time::Instant;

mod stepper;

use stepper::Stepper;
mod output;
mod step;

use output::write_walls_file;

/// The keys of `[health]` that differ between `a` and `b`, as `key: old → new`.
fn health_change(a: &crate::case::HealthSpec, b: &crate::case::HealthSpec) -> String {
    let lines = |h: &crate::case::HealthSpec| -> Vec<String> {
        toml::to_string(h)
            .unwrap_or_default()
            .lines()
            .map(str::to_string)
            .collect()
    };
    let (la, lb) = (lines(a), lines(b));
    la.iter()
        .zip(&lb)
        .filter(|(x, y)| x != y)
        .map(|(x, y)| {
            let key = x.split(" = ").next().unwrap_or(x);
            let old = x.split(" = ").nth(1).unwrap_or("");
            let new = y.split(" = ").nth(1).unwrap_or("");
            format!("{key}: {old} → {new}")
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The case a resumed run goes on with: the checkpoint's, with the two things the user may change
/// in the run's `case.toml` between sessions — the `[health]` table (to continue a run a check
/// stopped) and `time.t_end` (to run on, or stop sooner, past the checkpoint's time) — each
/// change recorded as a warning. The run stopped before its old end, so it goes on bitwise as a
/// run to the new end from the start would (tested).
fn reconcile(
    mut case: Case,
    on_disk: Case,
    case_path: &Path,
    state: &State,
    book: &mut Book,
) -> Result<Case, RunError> {
    let mut kept = case.clone();
    kept.health = on_disk.health;
    kept.time.t_end = on_disk.time.t_end;
    if on_disk != kept {
        return Err(RunError::Resume(format!(
            "{} differs from the case the checkpoint was written for beyond its [health] table \
             and time.t_end; a changed case is a new run",
            case_path.display()
        )));
    }
    let at = format!(
        "resumed at step {}, t = {}",
        book.steps,
        crate::text::num(state.t)
    );
    if on_disk.health != case.health {
        let change = health_change(&case.health, &on_disk.health);
        book.warnings
            .push(format!("{at} with [health] changed: {change}"));
        case.health = on_disk.health;
    }
    let (old, new) = (case.time.t_end, on_disk.time.t_end);
    if new != old {
        if new <= state.t {
            return Err(RunError::Resume(format!(
                "{}: time.t_end = {} is not after the checkpoint's time t = {}",
                case_path.display(),
                crate::text::num(new),
                crate::text::num(state.t)
            )));
        }
        book.warnings.push(format!(
            "{at} with time.t_end changed: {} → {}",
            crate::text::num(old),
            crate::text::num(new)
        ));
        case.time.t_end = new;
    }
    Ok(case)
}

impl From<&Energies> for FinalEnergies {
    fn from(e: &Energies) -> Self {
        Self {
            t: e.t,
            e_k: e.e_k,
            e_p: e.e_p,
            e_c: e.e_c,
            e_i: e.e_i,
            budget: e.budget,
            residual: e.residual,
            residual_internal: e.residual_internal,
        }
    }
}

/// The run in progress: the state, its bookkeeping and the open outputs.
pub(super) struct Driver<'c> {
    case: Case,
    cfg: &'c RunConfig,
    setup: Setup,
    state: State,
    /// The state before the current step (the last good state if the step goes bad).
    prev: State,
    origin: EnergyOrigin,
    /// When the budget checks start (`health::settling_time`).
    budget_from: f64,
    ws: Workspace,
    /// The scheme's storage for the snapshots' per-particle dissipation (kept apart from the
    /// stepping one, so that a snapshot leaves the steps untouched).
    snap_ws: Workspace,
    rk: Rk4,
    /// Where the steps are taken: the vectorised passes, the plain form, or the ranks.
    stepper: Stepper<'c>,
    diag: Diagnostics,
    /// Time of the state the diagnostics hold.
    diag_t: f64,
    csv: CsvSeries,
    /// The gauges and probes.csv.
    gauges: Gauges,
    /// The conserving walls' E_w(0) (docs/theory.md §3.5), and the cell list that E_w takes.
    wall_e0: f64,
    wall_cells: CellList,
    book: Book,
    started: Instant,
    last_checkpoint: Instant,
    next_checkpoint_t: f64,
    /// The run directory's lock, held for the whole run.
    _lock: DirLock,
}

/// The header of the case's energy.csv (the column groups its tables call for).
fn energy_header(case: &Case, decomposition: bool) -> Vec<&'static str> {
    EnergyRow::header(case.energy_groups(), decomposition)
}

/// The static blocks of snapshots.pvd: the dummy wall particles, where the case has them.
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
        (csv, gauges): (CsvSeries, Gauges),
        book: Book,
        lock: DirLock,
    ) -> Self {
        let mut setup = setup;
        setup.scheme.simd = cfg.simd;
        let origin = EnergyOrigin::new(&setup.state, &setup.scheme.physics)
            .with_tank(setup.scheme.tank.as_ref(), &setup.state);
        let budget_from = settling_time(&setup.state, &setup.scheme.physics);
        let mut wall_cells = CellList::default();
        // (a start that the cell list refuses fails at its first step; NaN keeps it visible)
        let wall_e0 = setup
            .scheme
            .wall_energy(&setup.state.pos, &setup.state.mass, &mut wall_cells)
            .unwrap_or(f64::NAN);
        let mut d = Driver {
            wall_e0,
            wall_cells,
            budget_from,
            case,
            cfg,
            prev: state.clone(),
            state,
            setup,
            origin,
            ws: Workspace::default(),
            snap_ws: Workspace::default(),
            rk: Rk4::new(cfg.keep_awake),
            stepper: Stepper::Fast,
            diag: Diagnostics::default(),
            diag_t: f64::NAN,
            csv,
            gauges,
            book,
            started: Instant::now(),
            last_checkpoint: Instant::now(),
            next_checkpoint_t: f64::INFINITY,
            _lock: lock,
        };
        d.next_checkpoint_t = d.next_checkpoint_after(d.state.t);
        d
    }

    /// A new run: write case.toml, reference.csv, the CSV header and snapshot 0.
    pub(super) fn fresh(
        case: &Case,
        cfg: &'c RunConfig,
        obs: &mut dyn Observer,
    ) -> Result<Self, RunError> {
        let mut setup = case.build()?;
        let dir = &cfg.out_dir;
        let lock = super::dir::prepare_fresh(dir, cfg.force)?;
        if let Some(settling) = case.settling(&setup.state) {
            let report = pack(case, &mut setup, &settling, obs)?;
            let path = dir.join(PACKING_FILE);
            let text = serde_json::to_string_pretty(&report).expect("a report serialises");
            atomic_write(&path, text.as_bytes()).map_err(io_err(&path))?;
            let path = dir.join(PACKED_STATE);
            let bytes = postcard::to_allocvec(&setup.state).expect("a state serialises");
            crate::output::checkpoint::write(&path, &bytes).map_err(io_err(&path))?;
        }
        let case_path = dir.join("case.toml");
        atomic_write(&case_path, case.to_toml().as_bytes()).map_err(io_err(&case_path))?;
        if let Some(app) = crate::apps::app_of(case) {
            app.on_start(case, dir)?;
        }
        if cfg.snapshots {
            let snap_dir = dir.join("snapshots");
            crate::output::ensure_real_dir(&snap_dir).map_err(io_err(&snap_dir))?;
            write_walls_file(dir, &setup)?;
            if case.packing.is_some() {
                let path = snap_dir.join("packed.vtu");
                let s = &setup.scheme;
                crate::output::snapshot::write_snapshot(
                    &path,
                    &s.domain,
                    &s.physics,
                    &setup.state,
                    None,
                )
                .map_err(io_err(&path))?;
            }
        }
        let columns = dir.join("columns.csv");
        atomic_write(
            &columns,
            crate::records::columns_csv(case.is_si()).as_bytes(),
        )
        .map_err(io_err(&columns))?;
        let csv_path = dir.join("energy.csv");
        let csv = CsvSeries::create(&csv_path, &energy_header(case, cfg.decomposition))
            .map_err(io_err(&csv_path))?;
        let gauges = Gauges::open(case, dir, None)?;
        let state = setup.state.clone();
        let mut d = Driver::assemble(
            case.clone(),
            cfg,
            setup,
            state,
            (csv, gauges),
            Book::default(),
            lock,
        );
        d.gauges.row(&d.setup.scheme, &d.state, 0)?;
        let ph = d.setup.scheme.physics;
        let dec0 = d.sample()?;
        d.book.last_dec = dec0;
        d.book.scale = EnergyScale::new(d.origin.e_m0);
        d.book.last = d.origin.energies(&d.state, &ph, &mut d.book.scale);
        d.book.pending = Some(Pending {
            e: d.book.last,
            m: monitors(&d.state, &d.setup.scheme),
            d: dec0,
        });
        d.snapshot(0)?;
        Ok(d)
    }

    /// Continue the run of `dir` from its checkpoint.
    pub(super) fn resume(dir: &Path, cfg: &'c RunConfig) -> Result<Self, RunError> {
        let lock = super::dir::lock(dir)?;
        let sum_path = dir.join("summary.json");
        if sum_path.exists() {
            // its energy.csv and summary are final: continuing would cut them back to the
            // checkpoint and leave a summary that no longer describes them
            return Err(RunError::Resume(format!(
                "{} holds a completed run ({}): there is nothing to resume",
                dir.display(),
                sum_path.display()
            )));
        }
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
        let case_path = dir.join("case.toml");
        let on_disk = Case::from_file(&case_path)?;
        let mut book = book;
        let case = reconcile(
            Case::from_toml(&case_text)?,
            on_disk,
            &case_path,
            &state,
            &mut book,
        )?;
        let mut setup = case.build()?;
        if case.packing.is_some() {
            // the budget's origin is the packed start, not the lattice
            setup.state = read_packed(dir)?;
        }
        if setup.state.len() != state.len() || setup.state.mass != state.mass {
            return Err(RunError::Resume(format!(
                "{}: the checkpoint's particles do not belong to this case",
                ck_path.display()
            )));
        }
        let csv_path = dir.join("energy.csv");
        let csv = CsvSeries::resume(
            &csv_path,
            &energy_header(&case, decomposition),
            book.csv_bytes,
        )
        .map_err(io_err(&csv_path))?;
        let gauges = Gauges::open(&case, dir, Some(book.probe_bytes))?;
        if snapshots {
            let snap_dir = dir.join("snapshots");
            crate::output::ensure_real_dir(&snap_dir).map_err(io_err(&snap_dir))?;
            let statics = write_walls_file(dir, &setup)?;
            let pvd_path = dir.join("snapshots.pvd");
            book.pvd
                .write(&pvd_path, &statics)
                .map_err(io_err(&pvd_path))?;
        }
        let d = Driver::assemble(case, cfg, setup, state, (csv, gauges), book, lock);
        Ok(d)
    }

    pub(super) fn run(&mut self, obs: &mut dyn Observer) -> Result<(), RunError> {
        while self.state.t < self.t_end() - self.eps_t() {
            self.step(obs)?;
            self.between_steps()?;
        }
        Ok(())
    }

    /// The last row and summary.json.
    pub(super) fn finish(mut self) -> Result<Summary, RunError> {
        let csv_path = self.dir().join("energy.csv");
        self.write_pending_row(&csv_path)?;
        let tank = match &self.case.tank {
            Some(spec) => {
                let rows = EnergyRow::read(&csv_path).map_err(io_err(&csv_path))?;
                super::rows::tank_summary(spec, &rows)
            }
            None => None,
        };
        let b = &self.book;
        let last = b.last;
        let decomposition = b.last_dec.map(|s| decomposition_summary(&last, &s));
        let losses = Losses::new(
            &last.budget,
            last.residual * b.scale.value(),
            decomposition.as_ref(),
            self.case.has_held().then_some(last.e_w),
        );
        let mut warnings = b.warnings.clone();
        // at the end only: the summary's warnings are printed with it
        warnings.extend(super::health::numerical_warning(&losses, &self.case.health));
        let wall = b.wall + self.started.elapsed().as_secs_f64();
        let n = self.state.len();
        let summary = Summary {
            name: self.case.name.clone(),
            status: "completed".into(),
            e_m0: self.origin.e_m0,
            energy_scale: b.scale.value(),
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
            final_energies: FinalEnergies::from(&last),
            decomposition,
            warnings,
            tank,
            losses: Some(losses),
            packing: self.packing_report()?,
            ranks: self.ranks_report(),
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

    /// The energy row still held, with the powers at the final time (one diagnostic
    /// evaluation: the state is not changed).
    fn write_pending_row(&mut self, csv_path: &Path) -> Result<(), RunError> {
        if let Some(p) = self.book.pending.take() {
            let s = &self.state;
            let (pw, tank) = crate::integrator::evaluate(
                &self.setup.scheme,
                &mut self.ws,
                &s.pos,
                &s.vel,
                &s.rho,
                &s.mass,
                s.t,
                s.rig,
            )
            .map_err(|source| RunError::Neighbours {
                step: self.book.steps,
                t: s.t,
                source,
            })?;
            let row = energy_row(
                &p.e,
                &pw,
                &p.m,
                p.d.as_ref(),
                self.case.energy_groups(),
                tank.as_ref(),
            );
            self.csv.row(&row.cells()).map_err(io_err(csv_path))?;
        }
        Ok(())
    }
}

impl Driver<'_> {
    /// The packing's report that the fresh start wrote, if the case packs.
    fn packing_report(&self) -> Result<Option<crate::packing::PackingReport>, RunError> {
        if self.case.packing.is_none() {
            return Ok(None);
        }
        let path = self.dir().join(PACKING_FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| RunError::Read {
            path: path.display().to_string(),
            source,
        })?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| RunError::Resume(format!("{}: {e}", path.display())))
    }
}

/// The packing's report in the run directory (read back into summary.json at the end).
pub(super) const PACKING_FILE: &str = "packing.json";
/// The packed start (t = 0) in the run directory, in the checkpoint's framing: a resumed run
/// takes its budget's origin from it and never packs again.
pub(super) const PACKED_STATE: &str = "packed.bin";

/// The packed start of the run in `dir`.
fn read_packed(dir: &Path) -> Result<State, RunError> {
    let path = dir.join(PACKED_STATE);
    let bytes = crate::output::checkpoint::read(&path)?;
    postcard::from_bytes(&bytes)
        .map_err(|e| RunError::Resume(format!("{}: not a packed state ({e})", path.display())))
}

/// Settle `setup`'s particles (docs/theory.md §4.4) and set the case's initial velocities where
/// they settled; a settling that moved a particle further than `packing.max_displacement` Δx is
/// refused (the start was not at rest).
fn pack(
    case: &Case,
    setup: &mut Setup,
    settling: &crate::packing::Settling,
    obs: &mut dyn Observer,
) -> Result<crate::packing::PackingReport, RunError> {
    let dx = case.particles.dx;
    let (mut state, report) = crate::packing::settle(
        &setup.scheme,
        &setup.control,
        &setup.state,
        settling,
        dx,
        &mut |t, t_max, ratio| obs.packing(t, t_max, ratio),
    )
    .map_err(|source| RunError::Neighbours {
        step: 0,
        t: 0.0,
        source,
    })?;
    let limit = settling.max_displacement;
    if report.max_displacement > limit {
        return Err(RunError::Packing(format!(
            "after {:.4} of settling a particle had moved by {:.3} Δx, more than \
             packing.max_displacement = {limit}: the initial state is not at rest under gravity \
             (a column with a free side collapses, water slides down a slope); packing holds \
             only starts at rest",
            report.settling_time, report.max_displacement
        )));
    }
    state.vel = case.velocities_at(&state.pos, &state.id)?;
    setup.state = state;
    Ok(report)
}
