//! The run driver: case → initial particles → RK4 steps → energy diagnostics → writers.
//!
//! Output directory layout: `case.toml` (the fully resolved inputs), `energy.csv` (one row per
//! energy interval, flushed as written), `snapshots/*.vtu` with `snapshots.pvd`, `summary.json`
//! and, when asked or when a run stops early, `checkpoint.bin`. Files other than the append-only
//! CSV are replaced atomically.
//!
//! [`driver`] holds the loop, [`health`] the checks after every step, [`book`] the bookkeeping
//! that a checkpoint carries.

mod book;
pub mod dir;
mod driver;
mod gauges;
pub mod health;
pub mod ranks;
mod rows;
pub mod three_d;

use crate::case::Case;
use crate::case::CaseError;
use crate::lanes::SimdForm;
use crate::neighbours::NeighbourError;
use crate::output::checkpoint::CheckpointError;
use crate::records::Summary;
use driver::Driver;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use thiserror::Error;

/// Why a run stopped.
#[derive(Debug, Error)]
pub enum RunError {
    #[error(transparent)]
    Case(#[from] CaseError),
    #[error("step {step}, t = {}: {source}", crate::text::num(*t))]
    Neighbours {
        step: u64,
        t: f64,
        source: NeighbourError,
    },
    #[error(
        "step {step}, t = {}: particle id {id} has {what}; the run has blown up (try a smaller \
         time step: lower time.courant_acoustic); {kept}",
        crate::text::num(*t)
    )]
    NonFinite {
        step: u64,
        t: f64,
        id: u64,
        /// What is wrong: "a non-finite position (NaN)", "a negative density (-0.3)".
        what: String,
        /// Where the last good state was kept.
        kept: String,
    },
    #[error(
        "step {step}, t = {}: stopped by a health check: {reason}; {kept}",
        crate::text::num(*t)
    )]
    Stopped {
        step: u64,
        t: f64,
        reason: String,
        kept: String,
    },
    #[error(
        "interrupted after step {step} at t = {}; checkpoint written to {checkpoint} \
         (continue with `sph-energy resume {dir}`)",
        crate::text::num(*t)
    )]
    Interrupted {
        step: u64,
        t: f64,
        checkpoint: String,
        /// The run directory, to resume.
        dir: String,
    },
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    #[error(
        "{dir} is in use by another sph-energy process (it holds the lock {dir}/.sph-energy.lock); \
         wait for it to finish or choose another --out"
    )]
    Locked { dir: String },
    #[error("{dir} holds {what} ({files}); pass --force to replace it, or choose another --out")]
    Occupied {
        dir: String,
        what: String,
        files: String,
    },
    #[error(transparent)]
    Memory(#[from] crate::resources::TooLarge),
    #[error("cannot resume: {0}")]
    Resume(String),
    #[error("packing: {0}")]
    Packing(String),
    #[error(transparent)]
    App(#[from] crate::apps::AppError),
    #[error("a run over ranks: {0}")]
    Ranks(String),
    #[error("{0}")]
    Backend(String),
    #[error("reading {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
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

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.display().to_string(),
        source,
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
    /// Progress of the packing's settling before t = 0: its simulated time, its limit, and
    /// E_K/(M|g|D) (docs/theory.md §4.4).
    fn packing(&mut self, _t: f64, _t_max: f64, _kinetic_ratio: f64) {}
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
    /// Keep the pool's threads waiting for work through each step
    /// ([`crate::integrator::Rk4::keep_awake`]).
    pub keep_awake: bool,
    /// Replace an earlier run's files in `out_dir` (otherwise a new run refuses them).
    pub force: bool,
    /// Take the steps in the plain n-dimensional form (the reference of a run over ranks, which
    /// takes it too) instead of the vectorised passes.
    pub plain: bool,
    /// Over ranks: cut the slabs again when the largest rank's particles exceed the mean by
    /// this fraction (default [`crate::integrator::dist::DEFAULT_IMBALANCE`]).
    pub imbalance: Option<f64>,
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
            force: false,
            plain: false,
            imbalance: None,
        }
    }
}

/// File name of the checkpoint inside a run directory.
pub const CHECKPOINT: &str = "checkpoint.bin";
/// File name of the last good snapshot written when a run is stopped by a health check.
pub const LAST_GOOD: &str = "last_good.vtu";

/// Run `case` to its end time, writing into `cfg.out_dir`.
pub fn run(case: &Case, cfg: &RunConfig, obs: &mut dyn Observer) -> Result<Summary, RunError> {
    run_on(case, cfg, obs, None)
}

/// [`run`] as rank 0 of `comm` (the others [`ranks::follow`] it) in the plain form, or as one
/// process without (the plain form with `cfg.plain`).
pub fn run_on(
    case: &Case,
    cfg: &RunConfig,
    obs: &mut dyn Observer,
    comm: Option<&dyn crate::comm::Comm>,
) -> Result<Summary, RunError> {
    let d = crate::resources::check_here(&case.size_phrase(), case.run_bytes())
        .map_err(RunError::from)
        .and_then(|_| Driver::fresh(case, cfg, obs));
    drive(d, cfg, obs, comm)
}

/// Run the driver `d` to its end (over the ranks of `comm` where given; the others told to
/// stop if it could not be set up).
fn drive(
    d: Result<Driver<'_>, RunError>,
    cfg: &RunConfig,
    obs: &mut dyn Observer,
    comm: Option<&dyn crate::comm::Comm>,
) -> Result<Summary, RunError> {
    let mut d = match d {
        Ok(d) => d,
        Err(e) => {
            if let Some(c) = comm {
                ranks::abort_followers(c);
            }
            return Err(e);
        }
    };
    d.use_stepper(cfg.plain, comm)?;
    let r = d.run(obs);
    d.stop_ranks();
    r?;
    d.finish()
}

/// Continue the run in `dir` from its `checkpoint.bin` to the case's end time. `cfg.snapshots`
/// and `cfg.decomposition` must be those of the original run (the checkpoint records them; see
/// [`checkpoint_options`]). The particles, the rows of energy.csv and summary.json (but for its
/// wall-clock figures) are bitwise those of an uninterrupted run.
pub fn resume(dir: &Path, cfg: &RunConfig, obs: &mut dyn Observer) -> Result<Summary, RunError> {
    resume_on(dir, cfg, obs, None)
}

/// [`resume`] as rank 0 of `comm` (any number of ranks), or as one process without.
pub fn resume_on(
    dir: &Path,
    cfg: &RunConfig,
    obs: &mut dyn Observer,
    comm: Option<&dyn crate::comm::Comm>,
) -> Result<Summary, RunError> {
    drive(Driver::resume(dir, cfg), cfg, obs, comm)
}

/// What a checkpoint records: (time, step, snapshots, decomposition).
pub fn checkpoint_options(dir: &Path) -> Result<(f64, u64, bool, bool), RunError> {
    // a run that is writing the directory is said so first (its checkpoint may not exist yet)
    drop(dir::lock(dir)?);
    let s = book::Saved::read(&dir.join(CHECKPOINT))?;
    Ok((s.state.t, s.book.steps, s.snapshots, s.decomposition))
}
