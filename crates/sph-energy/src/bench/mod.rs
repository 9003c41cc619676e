//! The benchmark harness behind `sph-energy bench` and the criterion benchmarks: RK4 steps of
//! the paper's standing wave (Re = 125, ε = 0.1) at a given resolution, timed, with a typed
//! report. Optional parts: the cost of the bitwise-reproducible reduction, the diagnostics' share
//! of a run, and the parallel efficiency measured in one process ([`scaling`]).

pub mod ranks;
mod scaling;
pub mod three_d;

pub use scaling::ScalingReport;

use crate::apps::standing_wave::StandingWave;
use crate::case::{Case, CaseError, Setup};
use crate::diagnostics::Diagnostics;
use crate::diagnostics::dissipation::Convention;
use crate::integrator::Rk4;
use crate::lanes::SimdForm;
use crate::neighbours::NeighbourError;
use crate::particles::State;
use crate::scheme::{PassTimes, Reduction, Scheme, Workspace};
use serde::Serialize;
use std::time::Instant;
use thiserror::Error;

/// Why a benchmark could not run.
#[derive(Debug, Error)]
pub enum BenchError {
    #[error(transparent)]
    Case(#[from] CaseError),
    #[error(transparent)]
    Neighbours(#[from] NeighbourError),
    #[error("{0}")]
    Input(String),
    #[error("setting up a thread pool: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
    #[error(
        "--scaling: the one-thread and {0}-thread steps gave different states (the scheme must \
         be bitwise independent of the thread count)"
    )]
    NotBitwise(usize),
    #[error("a co-run thread panicked")]
    Panicked,
    #[error(transparent)]
    Memory(#[from] crate::resources::TooLarge),
}

/// What to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchConfig {
    /// H/Δx of the standing wave.
    pub resolution: usize,
    /// A case to time instead of the standing wave (`bench --case FILE`).
    pub case: Option<Case>,
    /// RK4 steps timed (after two warm-up steps).
    pub steps: usize,
    /// Also time the steps with the unordered reduction.
    pub determinism: bool,
    /// Also time the diagnostics on the final state.
    pub diagnostics: bool,
    /// Rounds of the in-process parallel-efficiency measurement.
    pub scaling: Option<usize>,
    /// Also time the wall models on the dam break at the same resolution.
    pub walls: bool,
    pub simd: SimdForm,
    pub keep_awake: bool,
}

impl Default for BenchConfig {
    fn default() -> Self {
        Self {
            resolution: 100,
            case: None,
            steps: 40,
            determinism: false,
            diagnostics: false,
            scaling: None,
            walls: false,
            simd: SimdForm::Auto,
            keep_awake: true,
        }
    }
}

/// The benchmark's figures (`sph-energy bench --json` prints this object).
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub case: String,
    pub particles: usize,
    pub ghosts: usize,
    pub mean_neighbours: f64,
    pub rhs_evaluations: usize,
    pub steps: usize,
    pub wall_seconds: f64,
    pub pair_interactions_per_second: f64,
    pub particle_steps_per_second: f64,
    pub threads: usize,
    pub profile: &'static str,
    pub simd: &'static str,
    pub determinism: Option<DeterminismReport>,
    pub diagnostics: Option<DiagnosticsReport>,
    pub scaling: Option<ScalingReport>,
    pub walls: Option<WallsReport>,
    /// Each pass's wall seconds over the timed steps and its share of them.
    pub passes: PassReport,
    pub peak_rss_bytes: Option<u64>,
    pub peak_rss_bytes_per_particle: Option<f64>,
    /// [`State::digest`] of the state after the measured steps: equal on any thread count.
    pub state_digest: String,
}

/// Where a step's time goes: the passes of the right-hand side (summed over the four RK4
/// evaluations of every timed step), and the rest of the step (the stages' updates, the time
/// step, the rig), as shares of the timed wall time.
#[derive(Debug, Clone, Serialize)]
pub struct PassReport {
    pub seconds: PassTimes,
    pub neighbours_share: f64,
    pub walls_share: f64,
    pub delta_share: f64,
    pub pairs_share: f64,
    pub rates_share: f64,
    pub frame_share: f64,
    pub other_share: f64,
}

impl PassReport {
    fn new(p: PassTimes, wall: f64) -> Self {
        Self {
            seconds: p,
            neighbours_share: p.neighbours / wall,
            walls_share: p.walls / wall,
            delta_share: p.delta / wall,
            pairs_share: p.pairs / wall,
            rates_share: p.rates / wall,
            frame_share: p.frame / wall,
            other_share: (wall - p.total()).max(0.0) / wall,
        }
    }
}

/// The cost of the bitwise-reproducible (ordered) reduction of the powers.
#[derive(Debug, Clone, Serialize)]
pub struct DeterminismReport {
    pub ordered_wall_seconds: f64,
    pub unordered_wall_seconds: f64,
    pub throughput_ratio_ordered_over_unordered: f64,
    pub unordered_result_bitwise_equal: bool,
}

/// The diagnostics' cost, per evaluation and as a share of a run at the case's energy interval.
#[derive(Debug, Clone, Serialize)]
pub struct DiagnosticsReport {
    pub evaluations: usize,
    pub median_seconds_per_evaluation: f64,
    pub rhs_evaluations_equivalent: f64,
    pub energy_interval: f64,
    pub steps_per_energy_row: f64,
    pub added_wall_time_fraction: f64,
}

/// The wall models' cost: RK4 steps of the dam break of cases/dam_break.toml at H/Δx = the
/// benchmark's resolution, from its start (best of two alternated rounds each), with the box's
/// sides open (no wall at all: the reference), mirrored ghosts, dummy particles, and dummy
/// particles with δ-SPH and with δ-LES-SPH. A wall model's share of a step is
/// 1 − t(no walls)/t(model).
#[derive(Debug, Clone, Serialize)]
pub struct WallsReport {
    pub dam_break_particles: usize,
    pub wall_particles: usize,
    pub steps: usize,
    pub seconds_per_step_no_walls: f64,
    pub seconds_per_step_mirror: f64,
    pub seconds_per_step_dummy: f64,
    pub seconds_per_step_dummy_delta: f64,
    /// Dummy particles with δ-LES-SPH in place of δ-SPH (docs/theory.md §0.5).
    pub seconds_per_step_dummy_les: f64,
    pub mirror_share_of_step: f64,
    pub dummy_share_of_step: f64,
    pub dummy_over_mirror: f64,
    pub delta_share_of_step: f64,
    /// t(δ-LES-SPH)/t(δ-SPH), dummy walls both.
    pub les_over_delta: f64,
}

/// The dam break case (cases/dam_break.toml) the wall benchmark times.
const DAM_BREAK: &str = include_str!("../../../../cases/dam_break.toml");

/// The benchmark's case, built and warmed up by two RK4 steps.
pub struct Workload {
    pub case: Case,
    pub setup: Setup,
    /// The state after the warm-up steps: every timing starts from it.
    pub start: State,
    pub ws: Workspace,
    pub rk: Rk4,
}

impl Workload {
    /// The standing wave Re = 125, ε = 0.1 at `resolution`, with the given execution options.
    pub fn standing_wave(
        resolution: usize,
        simd: SimdForm,
        keep_awake: bool,
    ) -> Result<Self, BenchError> {
        let case = StandingWave::new(125.0, 0.1, resolution).case()?;
        Self::of_case(case, simd, keep_awake)
    }

    /// Any case, with the given execution options.
    pub fn of_case(case: Case, simd: SimdForm, keep_awake: bool) -> Result<Self, BenchError> {
        let mut setup = case.build()?;
        setup.scheme.simd = simd;
        let mut start = setup.state.clone();
        let mut ws = Workspace::default();
        let mut rk = Rk4::new(keep_awake);
        for _ in 0..2 {
            rk.step(
                &setup.scheme,
                &mut ws,
                &mut start,
                &setup.control,
                f64::INFINITY,
            )?;
        }
        Ok(Self {
            case,
            setup,
            start,
            ws,
            rk,
        })
    }

    /// `steps` RK4 steps from the start state with `scheme`: (wall seconds, pair interactions,
    /// the final state, the last Δt).
    pub fn measure(
        &mut self,
        scheme: &Scheme,
        steps: usize,
    ) -> Result<(f64, u64, State, f64), BenchError> {
        let mut s = self.start.clone();
        let start = Instant::now();
        let (mut pairs, mut dt) = (0u64, 0.0);
        for _ in 0..steps {
            let info = self.rk.step(
                scheme,
                &mut self.ws,
                &mut s,
                &self.setup.control,
                f64::INFINITY,
            )?;
            pairs += info.pairs;
            dt = info.dt;
        }
        Ok((start.elapsed().as_secs_f64(), pairs, s, dt))
    }
}

/// The case of `cfg` (its `--case` or the standing wave), checked against the memory at hand,
/// built and warmed up.
fn workload(cfg: &BenchConfig) -> Result<Workload, BenchError> {
    match &cfg.case {
        Some(case) => {
            crate::resources::check_here(&case.size_phrase(), case.run_bytes())?;
            Workload::of_case(case.clone(), cfg.simd, cfg.keep_awake)
        }
        None => {
            let n = cfg.resolution.saturating_mul(cfg.resolution);
            crate::resources::check_here(
                &format!(
                    "a benchmark of {n} particles (--resolution {})",
                    cfg.resolution
                ),
                crate::resources::run_bytes(n),
            )?;
            Workload::standing_wave(cfg.resolution, cfg.simd, cfg.keep_awake)
        }
    }
}

/// Run the benchmark of `cfg` on the current thread pool.
pub fn run_bench(cfg: &BenchConfig) -> Result<BenchReport, BenchError> {
    if cfg.steps == 0 {
        return Err(BenchError::Input("--steps must be at least 1".into()));
    }
    if cfg.scaling == Some(0) {
        return Err(BenchError::Input("--scaling needs at least 1 round".into()));
    }
    let mut w = workload(cfg)?;
    let scheme = w.setup.scheme.clone();
    w.ws.profile = Some(PassTimes::default());
    let (wall, pairs, state, dt) = w.measure(&scheme, cfg.steps)?;
    let passes = PassReport::new(w.ws.profile.take().unwrap_or_default(), wall);
    let diagnostics = if cfg.diagnostics {
        Some(time_diagnostics(&w, &state, wall, dt, cfg.steps)?)
    } else {
        None
    };
    let determinism = if cfg.determinism {
        // alternate the two, best of two rounds each, to keep the machine's noise out
        let (mut ordered, mut unordered, mut identical) = (wall, f64::INFINITY, true);
        let mut un = scheme.clone();
        un.reduction = Reduction::Unordered;
        for round in 0..2 {
            let (t, _, s, _) = w.measure(&un, cfg.steps)?;
            unordered = unordered.min(t);
            identical &= s == state;
            if round == 0 {
                ordered = ordered.min(w.measure(&scheme, cfg.steps)?.0);
            }
        }
        Some(DeterminismReport {
            ordered_wall_seconds: ordered,
            unordered_wall_seconds: unordered,
            throughput_ratio_ordered_over_unordered: unordered / ordered,
            unordered_result_bitwise_equal: identical,
        })
    } else {
        None
    };
    let scaling = match cfg.scaling {
        Some(rounds) => Some(scaling::measure(&mut w, &state, wall, cfg.steps, rounds)?),
        None => None,
    };
    let walls = if cfg.walls {
        Some(time_walls(cfg)?)
    } else {
        None
    };
    let n = state.len();
    let rhs = 4 * cfg.steps;
    let peak_rss = peak_rss_bytes();
    Ok(BenchReport {
        case: w.case.name.clone(),
        particles: n,
        state_digest: state.digest(),
        ghosts: w.ws.ghosts.len(),
        mean_neighbours: pairs as f64 / (rhs as f64 * n as f64),
        rhs_evaluations: rhs,
        steps: cfg.steps,
        wall_seconds: wall,
        pair_interactions_per_second: pairs as f64 / wall,
        particle_steps_per_second: (n * cfg.steps) as f64 / wall,
        threads: rayon::current_num_threads(),
        profile: if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        },
        simd: scheme.simd.name(),
        determinism,
        diagnostics,
        scaling,
        walls,
        passes,
        peak_rss_bytes: peak_rss,
        peak_rss_bytes_per_particle: peak_rss.map(|b| b as f64 / n as f64),
    })
}

/// The diagnostics timed on `state` (median of several evaluations after a warm-up) against the
/// steps' wall time.
fn time_diagnostics(
    w: &Workload,
    state: &State,
    wall: f64,
    dt: f64,
    steps: usize,
) -> Result<DiagnosticsReport, BenchError> {
    let scheme = &w.setup.scheme;
    let mut diag = Diagnostics::default();
    diag.evaluate(scheme, state, Convention::Standard)?; // warm-up
    let reps = (steps / 4).max(3);
    let mut times = Vec::with_capacity(reps);
    for _ in 0..reps {
        let start = Instant::now();
        diag.evaluate(scheme, state, Convention::Standard)?;
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let per_eval = times[times.len() / 2];
    let per_step = wall / steps as f64;
    // a run lands on every energy row, so a row takes ceil(interval / dt) steps
    let interval = w.case.time.energy_interval;
    let steps_per_row = (interval / dt).ceil();
    Ok(DiagnosticsReport {
        evaluations: reps,
        median_seconds_per_evaluation: per_eval,
        rhs_evaluations_equivalent: per_eval / (per_step / 4.0),
        energy_interval: interval,
        steps_per_energy_row: steps_per_row,
        added_wall_time_fraction: per_eval / (steps_per_row * per_step),
    })
}

/// The dam break with each wall model (see [`WallsReport`]).
fn time_walls(cfg: &BenchConfig) -> Result<WallsReport, BenchError> {
    use crate::case::{WallModelKind, WallsSpec};
    use crate::domain::Side;
    let mut base = Case::from_toml(DAM_BREAK)?;
    base.particles.dx = 1.0 / cfg.resolution as f64;
    base.probes.clear();
    // the density diffusion: none, the case's δ-SPH, or δ-LES-SPH in its place
    let with_model = |model: WallModelKind, diffusion: u8| {
        let mut c = base.clone();
        c.walls = Some(WallsSpec {
            model,
            layers: None,
            pressure: Default::default(),
        });
        if diffusion != 1 {
            c.delta_sph = None;
        }
        if diffusion == 2 {
            c.les = Some(crate::case::LesSpec {
                c_s: 0.12,
                c_delta: 1.5,
                filter: 2.0,
                cap: 0.2,
            });
        }
        c
    };
    let mut open = with_model(WallModelKind::Mirror, 0);
    for s in [
        &mut open.domain.x_min,
        &mut open.domain.x_max,
        &mut open.domain.z_min,
        &mut open.domain.z_max,
    ] {
        *s = Side::Open;
    }
    let cases = [
        open,
        with_model(WallModelKind::Mirror, 0),
        with_model(WallModelKind::Dummy, 0),
        with_model(WallModelKind::Dummy, 1),
        with_model(WallModelKind::Dummy, 2),
    ];
    let mut loads = cases
        .into_iter()
        .map(|c| Workload::of_case(c, cfg.simd, cfg.keep_awake))
        .collect::<Result<Vec<_>, _>>()?;
    let n = loads.len();
    let mut best = [f64::INFINITY; 5];
    for round in 0..2 {
        for k in 0..n {
            // alternate the order between rounds so that the machine's drift cancels
            let k = if round == 0 { k } else { n - 1 - k };
            let scheme = loads[k].setup.scheme.clone();
            let t = loads[k].measure(&scheme, cfg.steps)?.0 / cfg.steps as f64;
            best[k] = best[k].min(t);
        }
    }
    let [open_t, mirror, dummy, dummy_delta, dummy_les] = best;
    Ok(WallsReport {
        dam_break_particles: loads[2].start.len(),
        wall_particles: loads[2].ws.ghosts.len(),
        steps: cfg.steps,
        seconds_per_step_no_walls: open_t,
        seconds_per_step_mirror: mirror,
        seconds_per_step_dummy: dummy,
        seconds_per_step_dummy_delta: dummy_delta,
        seconds_per_step_dummy_les: dummy_les,
        mirror_share_of_step: 1.0 - open_t / mirror,
        dummy_share_of_step: 1.0 - open_t / dummy,
        dummy_over_mirror: dummy / mirror,
        delta_share_of_step: 1.0 - dummy / dummy_delta,
        les_over_delta: dummy_les / dummy_delta,
    })
}

/// Peak resident set size of this process (Linux: VmHWM of /proc/self/status).
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
