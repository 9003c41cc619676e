//! A 3D run (a 3D case file, [`crate::case::three_d`], or SPHERIC test 2,
//! [`crate::apps::spheric2`]): RK4 steps of the 3D scheme from the water at rest, and in the run
//! directory `case.toml` (for a case file), `energy.csv` (the energies, every term of the ledger,
//! the closures IV.32–33 and the enstrophy term every `energy_interval`), `gauges.csv` (the
//! gauges at the first step end past each multiple of `gauge_interval`, and the front's x),
//! `snapshots/*.vtu` with `snapshots.pvd` (ParaView) and `summary.json`.

mod assemble;
mod engine;
mod rows;
mod saved;
mod spec;

pub use spec::{Options3d, Run3d, Summary3d};

pub use super::ranks::{abort_followers, follow};
pub(crate) use engine::control;

use super::dir::{self, DirLock};
use super::{CHECKPOINT, CheckpointEvery, RunError};
use crate::case::three_d::{Case3d, Gauge3d};
use crate::comm::Comm;
use crate::diagnostics::energy::{EnergyOrigin, EnergyScale};
use crate::diagnostics::enstrophy_nd::enstrophy_powers;
use crate::diagnostics::free_surface_nd::surface_term;
use crate::integrator::TimeStepControl;
use crate::kernel::WendlandC2;
use crate::neighbours::CellList;
use crate::output::checkpoint;
use crate::output::{Collection as Pvd, CsvSeries, atomic_write, format_f64};
use crate::particles::State;
use crate::scheme::nd::SchemeNd;
use assemble::{Parts, open_series};
use engine::Engine;
use rows::Enstrophy;
use saved::{Book3d, LAYOUT, Saved3d, pack};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Instant;

pub(super) fn io(path: &Path) -> impl Fn(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// A 3D run in progress.
struct Driver3d<'a> {
    out: PathBuf,
    opts: &'a Options3d,
    case_text: String,
    spec: Run3d,
    scheme: SchemeNd<3>,
    gauge_list: Vec<Gauge3d>,
    kernel: WendlandC2,
    ctl: TimeStepControl,
    dx: f64,
    origin: EnergyOrigin<3>,
    /// A moving tank's lab-frame E_M at t = 0 (0 for a fixed tank).
    e_m0_lab: f64,
    /// The packed start, kept for the checkpoint.
    start: Option<State<3>>,
    state: State<3>,
    energy: CsvSeries,
    gauges: CsvSeries,
    cells: CellList<3>,
    /// The free-surface detector's cloud (fluid and walls).
    cloud: CellList<3>,
    engine: Engine<'a>,
    book: Book3d,
    started: Instant,
    last_checkpoint: Instant,
    next_checkpoint_t: f64,
    _lock: DirLock,
}

/// Run `case` as `spec` says into `out` (a fresh run directory, or one replaced with
/// `opts.force`), its case.toml there as what was run; `progress` told how it goes now and then.
pub fn run_3d(
    case: &Case3d,
    spec: &Run3d,
    out: &Path,
    opts: &Options3d,
    progress: &mut dyn FnMut(&str),
) -> Result<Summary3d, RunError> {
    run_3d_on(case, spec, out, opts, None, progress)
}

/// [`run_3d`] as rank 0 of `comm` (the others [`follow`] it), or as one process without.
pub fn run_3d_on(
    case: &Case3d,
    spec: &Run3d,
    out: &Path,
    opts: &Options3d,
    comm: Option<&dyn Comm>,
    progress: &mut dyn FnMut(&str),
) -> Result<Summary3d, RunError> {
    let mut started = false;
    let r = run_fresh(case, spec, out, opts, comm, &mut started, progress);
    if let (Some(c), false) = (comm, started) {
        abort_followers(c);
    }
    r
}

fn run_fresh(
    case: &Case3d,
    spec: &Run3d,
    out: &Path,
    opts: &Options3d,
    comm: Option<&dyn Comm>,
    started: &mut bool,
    progress: &mut dyn FnMut(&str),
) -> Result<Summary3d, RunError> {
    let setup = case.build()?; // before any file is written
    let lock = dir::prepare_fresh(out, opts.force)?;
    let mut written = case.clone();
    let t = &mut written.time;
    (t.t_end, t.energy_interval, t.gauge_interval) =
        (spec.t_end, spec.energy_interval, Some(spec.gauge_interval));
    t.courant_acoustic = spec.courant_acoustic;
    if spec.snapshot_interval.is_finite() {
        t.snapshot_interval = spec.snapshot_interval;
    }
    let case_text = toml::to_string(&written).expect("a case serialises");
    let path = out.join("case.toml");
    atomic_write(&path, case_text.as_bytes()).map_err(io(&path))?;
    let scheme = setup.scheme;
    let ctl = engine::control(&scheme, spec);
    progress(&format!(
        "3D: {} particles, {} wall particles, dx = {:.4}, h = {:.4}",
        setup.state.len(),
        scheme.walls.as_ref().map_or(0, |w| w.len()),
        setup.dx,
        scheme.kernel.h
    ));
    let (state, report) = if let Some(ps) = &spec.packing {
        let (st, r) = pack(&scheme, &ctl, &setup.state, setup.dx, ps, progress)?;
        (st, Some(r))
    } else {
        (setup.state, None)
    };
    let origin = EnergyOrigin::new(&state, &scheme.physics);
    let mut scale = EnergyScale::new(origin.e_m0);
    let last = origin.frame_energies(&state, &scheme.physics, &mut scale);
    let csv = open_series(out, &scheme, &setup.gauges, None)?;
    let snap_dir = out.join("snapshots");
    std::fs::create_dir_all(&snap_dir).map_err(io(&snap_dir))?;
    rows::write_walls(&scheme, &snap_dir)?;
    let book = Book3d {
        steps: 0,
        pairs: 0,
        next_e: 0.0,
        next_g: 0.0,
        next_s: 0.0,
        max_res: 0.0,
        max_res_i: 0.0,
        max_res_lab: 0.0,
        dec: Enstrophy::default(),
        scale,
        last,
        pvd: Pvd::from_entries(Vec::new()),
        energy_bytes: 0,
        gauge_bytes: 0,
        wall: 0.0,
        packing: report,
    };
    let start = spec.packing.is_some().then(|| state.clone());
    let parts = Parts {
        case_text,
        spec: *spec,
        scheme,
        gauge_list: setup.gauges,
        dx: setup.dx,
        start,
    };
    let t0 = state.clone();
    *started = true;
    let engine = engine_for(comm, &parts, &state, opts, 0)?;
    let d = Driver3d::assemble(out, opts, parts, &t0, state, csv, book, lock, engine);
    d.go(progress)
}

/// The stepping of a run: this process's, or over the ranks of `comm` (started here).
fn engine_for<'c>(
    comm: Option<&'c dyn Comm>,
    parts: &Parts,
    state: &State<3>,
    opts: &Options3d,
    steps: u64,
) -> Result<Engine<'c>, RunError> {
    match comm {
        None => Ok(Engine::local()),
        Some(c) => {
            let threshold = opts
                .imbalance
                .unwrap_or(crate::integrator::dist::DEFAULT_IMBALANCE);
            Engine::ranks(
                c,
                &parts.scheme,
                &parts.case_text,
                &parts.spec,
                state,
                (threshold, steps),
            )
        }
    }
}

/// Continue the 3D run in `dir` from its checkpoint.bin to the end time of its case.toml (which
/// may have been raised, or lowered to a time past the checkpoint's; nothing else in it may
/// change). The rows and snapshots are bitwise those of an uninterrupted run.
pub fn resume_3d(
    dir: &Path,
    opts: &Options3d,
    progress: &mut dyn FnMut(&str),
) -> Result<Summary3d, RunError> {
    resume_3d_on(dir, opts, None, progress)
}

/// [`resume_3d`] as rank 0 of `comm` (the others [`follow`] it; any number of ranks, whatever
/// the run was started on), or as one process without.
pub fn resume_3d_on(
    dir: &Path,
    opts: &Options3d,
    comm: Option<&dyn Comm>,
    progress: &mut dyn FnMut(&str),
) -> Result<Summary3d, RunError> {
    let mut started = false;
    let r = resume(dir, opts, comm, &mut started, progress);
    if let (Some(c), false) = (comm, started) {
        abort_followers(c);
    }
    r
}

fn resume(
    dir: &Path,
    opts: &Options3d,
    comm: Option<&dyn Comm>,
    started: &mut bool,
    progress: &mut dyn FnMut(&str),
) -> Result<Summary3d, RunError> {
    let lock = dir::lock(dir)?;
    let sum_path = dir.join("summary.json");
    if sum_path.exists() {
        return Err(RunError::Resume(format!(
            "{} holds a completed run ({}): there is nothing to resume",
            dir.display(),
            sum_path.display()
        )));
    }
    let ck_path = dir.join(CHECKPOINT);
    let saved = Saved3d::read(&ck_path)?;
    let case_path = dir.join("case.toml");
    let case = Case3d::from_file(&case_path)?;
    let mut was = Case3d::from_toml(&saved.case_text)?;
    was.time.t_end = case.time.t_end;
    if was != case {
        return Err(RunError::Resume(format!(
            "{} differs from the case the checkpoint was written for in more than time.t_end",
            case_path.display()
        )));
    }
    let mut spec = saved.spec;
    spec.t_end = case.time.t_end;
    if spec.t_end <= saved.state.t {
        return Err(RunError::Resume(format!(
            "{}: time.t_end = {} is not after the checkpoint's time t = {}",
            case_path.display(),
            spec.t_end,
            saved.state.t
        )));
    }
    let setup = case.build()?;
    let start = saved.start.clone().unwrap_or(setup.state);
    if start.len() != saved.state.len() || start.mass != saved.state.mass {
        return Err(RunError::Resume(format!(
            "{}: the checkpoint's particles do not belong to this case",
            ck_path.display()
        )));
    }
    let scheme = setup.scheme;
    let book = saved.book;
    let csv = open_series(dir, &scheme, &setup.gauges, Some(&book))?;
    let snap_dir = dir.join("snapshots");
    std::fs::create_dir_all(&snap_dir).map_err(io(&snap_dir))?;
    rows::write_walls(&scheme, &snap_dir)?;
    rows::write_pvd(&scheme, &book.pvd, dir)?;
    progress(&format!(
        "resumed at step {}, t = {} (to {} s)",
        book.steps, saved.state.t, spec.t_end
    ));
    let parts = Parts {
        case_text: saved.case_text,
        spec,
        scheme,
        gauge_list: setup.gauges,
        dx: setup.dx,
        start: saved.start,
    };
    let steps = book.steps;
    *started = true;
    let engine = engine_for(comm, &parts, &saved.state, opts, steps)?;
    let d = Driver3d::assemble(
        dir,
        opts,
        parts,
        &start,
        saved.state,
        csv,
        book,
        lock,
        engine,
    );
    d.go(progress)
}

impl Driver3d<'_> {
    /// Run to the end and write the summary; the ranks told to stop whatever the outcome.
    fn go(mut self, progress: &mut dyn FnMut(&str)) -> Result<Summary3d, RunError> {
        let r = self.run(progress);
        self.engine.stop();
        r?;
        self.finish()
    }

    /// Whether a row is due at the state's time (the whole state is then needed).
    fn rows_due(&self) -> bool {
        let (t, b, s) = (self.state.t, &self.book, &self.spec);
        let last = s.snapshot_interval.is_finite()
            && t >= s.t_end - 1e-12
            && b.pvd.entries().last().is_none_or(|e| e.0 < t);
        t >= b.next_e - 1e-12 || t >= b.next_g - 1e-12 || t >= b.next_s - 1e-12 || last
    }

    fn next_checkpoint_after(&self, t: f64) -> f64 {
        match self.opts.checkpoint_every {
            Some(CheckpointEvery::Simulated(dt)) => ((t / dt + 1e-9).floor() + 1.0) * dt,
            _ => f64::INFINITY,
        }
    }

    fn nb(&self) -> impl Fn(crate::neighbours::NeighbourError) -> RunError + use<> {
        let (step, t) = (self.book.steps, self.state.t);
        move |source| RunError::Neighbours { step, t, source }
    }

    /// The rows due at the state's time: energies (with the enstrophy term), gauges, snapshot.
    fn rows(&mut self) -> Result<(), RunError> {
        if self.rows_due() {
            self.engine.sync(&mut self.state);
        }
        let (t, b) = (self.state.t, &mut self.book);
        let ph = &self.scheme.physics;
        if t >= b.next_e - 1e-12 {
            b.last = self.origin.frame_energies(&self.state, ph, &mut b.scale);
            b.max_res = b.max_res.max(b.last.residual.abs());
            b.max_res_i = b.max_res_i.max(b.last.residual_internal.abs());
            let s = &self.state;
            let (p_omega, p_b) = enstrophy_powers(
                &s.pos,
                &s.vel,
                &s.rho,
                &s.mass,
                ph.mu,
                &self.kernel,
                &self.scheme.domain,
                &mut self.cells,
            )
            .map_err(|source| RunError::Neighbours {
                step: b.steps,
                t,
                source,
            })?;
            let walls = self.scheme.walls.as_ref().map(|w| (&w.pos[..], &w.vol[..]));
            let fs = surface_term(
                &s.pos,
                &s.vel,
                &s.rho,
                &s.mass,
                walls,
                ph.mu,
                &self.kernel,
                &self.scheme.domain,
                (&mut self.cloud, &mut self.cells),
            )
            .map_err(|source| RunError::Neighbours {
                step: b.steps,
                t,
                source,
            })?;
            if b.steps > 0 {
                let half = 0.5 * (t - b.dec.t);
                b.dec.de_omega += half * (p_omega + b.dec.p_omega);
                b.dec.de_fs += half * (fs.p_fs + b.dec.p_fs);
            }
            (b.dec.t, b.dec.p_omega, b.dec.p_fs) = (t, p_omega, fs.p_fs);
            let lab = rows::lab_energies(&self.scheme, s).map(|l| {
                let c =
                    rows::lab_cells(l, self.e_m0_lab, &b.last, self.origin.e_m0, b.scale.value());
                b.max_res_lab = b.max_res_lab.max(c[2].abs());
                c
            });
            let rig = rows::groups(&self.scheme).1.then_some([s.rig.x, s.rig.v]);
            let path = self.out.join("energy.csv");
            self.energy
                .row(&rows::energy_row(&b.last, &b.dec, p_b, fs.area, lab, rig))
                .map_err(io(&path))?;
            b.energy_bytes = self.energy.bytes();
            b.next_e += self.spec.energy_interval;
        }
        if t >= b.next_g - 1e-12 {
            let mut row = vec![t];
            row.extend(rows::gauge_row(
                &self.scheme,
                &self.gauge_list,
                &self.state,
                &mut self.cells,
                &self.kernel,
            )?);
            let cells: Vec<String> = row.into_iter().map(format_f64).collect();
            let path = self.out.join("gauges.csv");
            self.gauges.row(&cells).map_err(io(&path))?;
            b.gauge_bytes = self.gauges.bytes();
            let gi = self.spec.gauge_interval;
            b.next_g = (t / gi).floor() * gi + gi;
        }
        // snapshots every interval, and the last state (where snapshots are written)
        let last = self.spec.snapshot_interval.is_finite()
            && t >= self.spec.t_end - 1e-12
            && b.pvd.entries().last().is_none_or(|e| e.0 < t);
        if t >= b.next_s - 1e-12 || last {
            let snap_dir = self.out.join("snapshots");
            rows::write_snapshot(&self.scheme, &self.state, &snap_dir, &mut b.pvd, &self.out)?;
            b.next_s += self.spec.snapshot_interval;
        }
        Ok(())
    }

    fn wall(&self) -> f64 {
        self.book.wall + self.started.elapsed().as_secs_f64()
    }

    /// checkpoint.bin of the state between two steps (every row due before it written).
    fn checkpoint(&mut self) -> Result<PathBuf, RunError> {
        self.engine.sync(&mut self.state);
        let mut book = self.book.clone();
        book.wall = self.wall();
        let saved = Saved3d {
            layout: LAYOUT,
            case_text: self.case_text.clone(),
            spec: self.spec,
            book,
            state: self.state.clone(),
            start: self.start.clone(),
        };
        let bytes = postcard::to_allocvec(&saved).expect("a checkpoint serialises");
        let path = self.out.join(CHECKPOINT);
        checkpoint::write(&path, &bytes).map_err(io(&path))?;
        self.last_checkpoint = Instant::now();
        Ok(path)
    }

    fn run(&mut self, progress: &mut dyn FnMut(&str)) -> Result<(), RunError> {
        let mut last_report = Instant::now();
        loop {
            self.rows()?;
            let t = self.state.t;
            if t >= self.spec.t_end - 1e-12 {
                return Ok(());
            }
            // a step never passes the next energy row (rows at exact times); gauges at step ends
            let dt_max = (self.book.next_e.min(self.spec.t_end) - t).max(1e-12);
            let (info, bad) = self
                .engine
                .step(&self.scheme, &mut self.state, &self.ctl, dt_max)
                .map_err(self.nb())?;
            self.book.steps += 1;
            self.book.pairs += info.pairs;
            let s = &self.state;
            if let Some(i) = bad {
                return Err(RunError::NonFinite {
                    step: self.book.steps,
                    t: s.t,
                    id: s.id[i],
                    what: format!("a density of {}", s.rho[i]),
                    kept: format!(
                        "the rows up to t = {} are in {}",
                        self.book.last.t,
                        self.out.display()
                    ),
                });
            }
            let due = match self.opts.checkpoint_every {
                Some(CheckpointEvery::Simulated(_)) => s.t >= self.next_checkpoint_t - 1e-12,
                Some(CheckpointEvery::Wall(w)) => self.last_checkpoint.elapsed().as_secs_f64() >= w,
                None => false,
            };
            if due {
                self.checkpoint()?;
                self.next_checkpoint_t = self.next_checkpoint_after(self.state.t);
            }
            if let Some(flag) = &self.opts.interrupt
                && flag.load(Ordering::Relaxed)
            {
                let path = self.checkpoint()?;
                return Err(RunError::Interrupted {
                    step: self.book.steps,
                    t: self.state.t,
                    checkpoint: path.display().to_string(),
                    dir: self.out.display().to_string(),
                });
            }
            if last_report.elapsed().as_secs_f64() > 10.0 {
                progress(&format!(
                    "t = {:.4} of {} s, step {}, residual {:.2e}, {:.0} s",
                    self.state.t,
                    self.spec.t_end,
                    self.book.steps,
                    self.book.last.residual,
                    self.wall()
                ));
                last_report = Instant::now();
            }
        }
    }

    fn finish(self) -> Result<Summary3d, RunError> {
        let b = &self.book;
        let wall = self.wall();
        let summary = Summary3d {
            particles: self.state.len(),
            wall_particles: self.scheme.walls.as_ref().map_or(0, |w| w.len()),
            dx: self.dx,
            h: self.kernel.h,
            c0: self.scheme.physics.c0,
            delta: self.scheme.delta,
            steps: b.steps,
            wall_seconds: wall,
            pairs: b.pairs,
            pairs_per_second: b.pairs as f64 / wall,
            peak_memory: crate::resources::peak_rss().unwrap_or(0),
            packing: b.packing,
            end: b.last,
            max_residual: b.max_res,
            max_residual_internal: b.max_res_i,
            max_residual_lab: b.max_res_lab,
            ranks: self.engine.report(),
        };
        let path = self.out.join("summary.json");
        let text = serde_json::to_string_pretty(&summary).expect("the summary serialises");
        atomic_write(&path, text.as_bytes()).map_err(io(&path))?;
        Ok(summary)
    }
}
