//! The command line: subcommands, their options and the value enums mirrored from the library.

use clap::{Args, Parser, Subcommand, ValueEnum};
use sph_energy::analytic::{InitKind, Method};
use sph_energy::integrator::TimeStepControl;
use sph_energy::run::CheckpointEvery;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "sph-energy",
    version,
    about = "WCSPH for viscous free-surface flows with a verified energy decomposition"
)]
pub struct Cli {
    /// Worker threads for every command (default: all cores; under mpirun, per rank: the node's
    /// cores shared among its ranks).
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    /// Let the pool's threads sleep between the passes of a step instead of waiting for work
    /// (for nodes shared with other jobs; the default spins when the threads fit the cores).
    #[arg(long, global = true)]
    pub no_spin: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Run a case file (TOML); under `mpirun -np N` (a build with the `mpi` feature) over N ranks,
    /// writing the files one process writes.
    Run {
        /// The case file.
        case: PathBuf,
        #[command(flatten)]
        out: OutArgs,
    },
    /// The paper's viscous standing wave (§V): build, optionally write as TOML, and run.
    StandingWave(StandingWaveArgs),
    /// SPHERIC test 2 in 3D: the dam break against a box (Kleefsman et al. 2005), with the
    /// energy budget, the height probes H1–H4 and the box's pressure sensors P1–P8.
    Spheric2(Spheric2Args),
    /// The linear viscous reference solution (E_K, E_P, E_M, ΔE_ω, ΔE_FS divided by E_M0; t in
    /// √(H/g)), by either of two independent methods.
    Analytic(AnalyticArgs),
    /// The paper's matrix Re × ε (or a subset, or a matrix file) at one resolution, each run in its
    /// own directory; completed runs of the same case are skipped (resume).
    Sweep(SweepArgs),
    /// The convergence of a case with resolution: the case run at each --dx (and, with --delta,
    /// at each δ), checkpointed and resumable like a sweep, then the report of every budget
    /// term and output at each Δx with its observed order, Richardson extrapolation and
    /// whether it converged (OUT/report/report.md, convergence.csv).
    Converge(ConvergeArgs),
    /// Table I, the figures and report.md/report.html of a sweep directory (into DIR/report/).
    Report {
        /// The sweep directory.
        dir: PathBuf,
        /// Report the completed runs when some runs of DIR/sweep.toml are missing (they are
        /// named in the report); without it the report is refused.
        #[arg(long)]
        allow_missing: bool,
    },
    /// Measure the solver's throughput on the standing wave (pair interactions per second).
    Bench(BenchArgs),
    /// Plots of one run (into RUN_DIR/plots/).
    Plot {
        /// The run directory.
        dir: PathBuf,
        /// Draw each gauge's pressure also averaged over a centred window of this width (in the
        /// case's time unit) beside the raw trace.
        #[arg(long, value_name = "WIDTH")]
        gauge_filter: Option<f64>,
        /// Draw the particles at the snapshots nearest these times (comma-separated, the case's
        /// time unit) instead of at evenly spaced ones, e.g. `--at 2.0,2.19`.
        #[arg(long, value_name = "T", value_delimiter = ',')]
        at: Vec<f64>,
    },
    /// Continue an interrupted or stopped run from RUN_DIR/checkpoint.bin to its end time; the
    /// result is bitwise that of an uninterrupted run.
    Resume {
        /// The run directory (with case.toml, energy.csv and checkpoint.bin).
        dir: PathBuf,
        #[command(flatten)]
        ckpt: CheckpointArgs,
    },
    /// Recompute the dissipation decomposition from the VTU snapshots of a finished run
    /// (writes DIR/decomposition.csv).
    Analyse {
        /// The run directory (with case.toml, snapshots.pvd and snapshots/).
        dir: PathBuf,
    },
}

#[derive(Args)]
pub struct OutArgs {
    /// Output directory (default: runs/<case-name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Do not write VTU snapshots.
    #[arg(long)]
    pub no_snapshots: bool,
    /// Do not evaluate the dissipation decomposition (MLS gradients, free surface) at the energy
    /// rows; the simulated particles are bitwise the same either way.
    #[arg(long)]
    pub no_decomposition: bool,
    /// Replace the files of an earlier run in the output directory (without it, a directory
    /// holding a run is refused).
    #[arg(long)]
    pub force: bool,
    /// Write the run's plots (RUN_DIR/plots/) when it ends.
    #[arg(long)]
    pub plots: bool,
    #[command(flatten)]
    pub ckpt: CheckpointArgs,
}

#[derive(Args, Clone)]
pub struct CheckpointArgs {
    /// Write RUN_DIR/checkpoint.bin every INTERVAL: a simulated time (`0.5`) or a wall-clock
    /// time (`90s`, `10m`, `2h`). A checkpoint is also written on SIGINT/SIGTERM and when a
    /// health check stops the run.
    #[arg(long, value_name = "INTERVAL")]
    pub checkpoint_every: Option<CheckpointEvery>,
    /// A 2D case: take the steps in the plain n-dimensional form (dummy walls of the box and of
    /// rectangular solids, δ-SPH, a fixed or moving tank) instead of the vectorised passes: the one-process reference of a run over MPI
    /// ranks, which takes it too (its files are this run's, byte for byte). Resume such a run
    /// with --plain.
    #[arg(long)]
    pub plain: bool,
    /// Over MPI ranks: cut the slabs again when the largest rank's particles exceed the mean by
    /// this fraction (default 0.1).
    #[arg(long, value_name = "FRACTION")]
    pub imbalance: Option<f64>,
}

#[derive(Args)]
pub struct BenchArgs {
    /// Resolution H/Δx of the standing wave (Re = 125, ε = 0.1).
    #[arg(long, default_value_t = 100)]
    pub resolution: usize,
    /// Time this case file instead of the standing wave (its walls, δ-SPH, tank motion and all):
    /// pairs/s, particle-steps/s and each pass's share of a step.
    #[arg(long, value_name = "FILE", conflicts_with = "resolution")]
    pub case: Option<std::path::PathBuf>,
    /// RK4 steps to time (after 2 warm-up steps).
    #[arg(long, default_value_t = 40)]
    pub steps: usize,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also time the same steps with an unordered (parallel tree) reduction of the powers, which
    /// is not bitwise reproducible across thread counts, and report the cost of determinism.
    #[arg(long)]
    pub determinism: bool,
    /// Also time the energy-decomposition diagnostics (MLS gradients, free-surface detection,
    /// dissipation powers) on the final state, and the share of a run's wall time they take at
    /// the case's default energy interval.
    #[arg(long)]
    pub diagnostics: bool,
    /// Also measure the parallel efficiency: ROUNDS rounds, each timing the same steps from the
    /// same state on one thread and on all the pool's threads (alternating which goes first), so
    /// that the machine's drift over minutes cancels in each round's ratio. Reports the median
    /// and the range of the per-round efficiencies (rate on N threads / (N × rate on one)), and
    /// checks that both give the bitwise same state. Beside each round, two references of what
    /// the machine itself gives N threads then: private register arithmetic, and the same
    /// one-thread steps run at once on every thread, each on its own copy (the workload's
    /// capacity: caches, memory, clock and the hypervisor included; it holds one more state and
    /// workspace per thread, which the peak memory printed then includes).
    #[arg(long, value_name = "ROUNDS")]
    pub scaling: Option<usize>,
    /// Also time the wall models on the dam break (cases/dam_break.toml) at the same
    /// resolution: steps with the box open (no walls), mirrored ghosts, dummy particles, and
    /// dummy particles with δ-SPH and with δ-LES-SPH, alternated; prints each one's share of a
    /// step.
    #[arg(long)]
    pub walls: bool,
    /// Time the domain decomposition of a 3D case (--case) over the ranks of the job
    /// (`mpirun -np N sph-energy bench --mpi --case C.toml`; alone, one rank): the steps over
    /// the ranks, the halo's share of a step, and on rank 0 the same steps on one process (the
    /// strong scaling, and the check that the ranks gave its bits).
    #[arg(long, requires = "case")]
    pub mpi: bool,
}

#[derive(Args)]
pub struct ConvergeArgs {
    /// The case file.
    #[arg(long)]
    pub case: PathBuf,
    /// The particle spacings, two to four (comma separated), e.g. 0.04,0.02,0.01: three or more
    /// with one ratio give the observed order.
    #[arg(long, value_delimiter = ',', required = true)]
    pub dx: Vec<f64>,
    /// δ-SPH coefficients (comma separated): one convergence study per value, in OUT/delta=V.
    #[arg(long, value_delimiter = ',')]
    pub delta: Option<Vec<f64>>,
    /// Ratios h/Δx (comma separated): one convergence study per value, in OUT/h_over_dx=V (at a
    /// fixed ratio SPH converges to a limit that still carries the ratio's discretisation
    /// error; a second ratio measures it).
    #[arg(long, value_delimiter = ',')]
    pub h_over_dx: Option<Vec<f64>>,
    /// Output directory (default runs/converge-<case name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Runs at once, as for `sweep`.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    #[command(flatten)]
    pub ckpt: CheckpointArgs,
}

#[derive(Args)]
pub struct SweepArgs {
    /// A study of any case instead of the paper's matrix: this case file run once per value of
    /// --vary (each run in OUT/KEY=VALUE; `report OUT` tabulates and plots the response).
    #[arg(long, conflicts_with_all = ["matrix", "re", "eps"])]
    pub case: Option<PathBuf>,
    /// With --case: KEY=V1,V2,… a dotted key of the case file and its values (e.g.
    /// tank.surge.period=3.7,4.1,4.6); several --vary vary together, value by value (e.g. the
    /// period with time.t_end).
    #[arg(long, requires = "case")]
    pub vary: Vec<String>,
    /// Matrix file (TOML: re = [...], eps = [...], resolution, init, t_end, snapshot_every);
    /// overrides the other matrix options.
    #[arg(long)]
    pub matrix: Option<PathBuf>,
    /// Resolution H/Δx.
    #[arg(long, default_value_t = 50)]
    pub resolution: usize,
    /// Reynolds numbers (comma separated; default the paper's five).
    #[arg(allow_negative_numbers = true, long, value_delimiter = ',')]
    pub re: Option<Vec<f64>>,
    /// Amplitudes ε (comma separated; default the paper's four).
    #[arg(allow_negative_numbers = true, long, value_delimiter = ',')]
    pub eps: Option<Vec<f64>>,
    /// Initial fields.
    #[arg(long, value_enum, default_value = "normal-mode")]
    pub init: InitArg,
    /// End time of every run in T_lin (default: the paper's t_f of each Re).
    #[arg(allow_negative_numbers = true, long = "t-end")]
    pub t_end: Option<f64>,
    /// Snapshot interval in T_lin.
    #[arg(allow_negative_numbers = true, long, default_value_t = 0.25)]
    pub snapshot_every: f64,
    /// Output directory (default runs/sweep-N<resolution>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// List the runs (index, parameters, state) and exit.
    #[arg(long)]
    pub list: bool,
    /// Run only the run with this index (for job arrays: SLURM --array, GNU parallel).
    #[arg(long)]
    pub only: Option<usize>,
    /// Runs at once, the threads (--threads) shared evenly among them, the longest runs first.
    /// The runs share nothing, so each gives bitwise what it gives alone; a run of a few
    /// thousand particles scales poorly over many threads, so on many cores several runs at
    /// once finish the matrix sooner (docs/performance.md).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    #[command(flatten)]
    pub ckpt: CheckpointArgs,
}

#[derive(Args)]
pub struct AnalyticArgs {
    /// Reynolds number Re = H√(gH)/ν.
    #[arg(allow_negative_numbers = true, long)]
    pub re: f64,
    /// kH (the paper: 2π, L = H).
    #[arg(allow_negative_numbers = true, long, default_value_t = 2.0 * std::f64::consts::PI)]
    pub kh: f64,
    /// Initial fields.
    #[arg(long, value_enum, default_value = "normal-mode")]
    pub init: InitArg,
    /// End time in T_lin (default: the paper's t_f for that Re).
    #[arg(allow_negative_numbers = true, long = "t-end")]
    pub t_end: Option<f64>,
    /// Output samples per T_lin.
    #[arg(allow_negative_numbers = true, long, default_value_t = 200.0)]
    pub samples_per_period: f64,
    /// Method: Laplace transform exact in y, or Chebyshev collocation.
    #[arg(long, value_enum, default_value = "laplace")]
    pub method: MethodArg,
    /// Output CSV file.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args)]
pub struct Spheric2Args {
    /// Particles over the column's 0.55 m depth (Δx = 0.55/n).
    #[arg(long, default_value_t = 20)]
    pub per_column: usize,
    /// End time, s.
    #[arg(allow_negative_numbers = true, long = "t-end", default_value_t = 6.0)]
    pub t_end: f64,
    /// δ-SPH's δ (0: none).
    #[arg(allow_negative_numbers = true, long, default_value_t = 0.1)]
    pub delta: f64,
    /// Speed of sound, m/s (default 10 √(2 g 0.55) = 32.9).
    #[arg(allow_negative_numbers = true, long)]
    pub c0: Option<f64>,
    /// h/Δx.
    #[arg(allow_negative_numbers = true, long, default_value_t = 2.0)]
    pub h_over_dx: f64,
    /// Acoustic Courant number C_a (docs/theory.md §4.3).
    #[arg(allow_negative_numbers = true, long, default_value_t = 1.0)]
    pub courant_acoustic: f64,
    /// Seconds between energy rows.
    #[arg(allow_negative_numbers = true, long, default_value_t = 0.01)]
    pub energy_interval: f64,
    /// Seconds between gauge rows (read at the first step end past each multiple).
    #[arg(allow_negative_numbers = true, long, default_value_t = 0.001)]
    pub gauge_interval: f64,
    /// Seconds between snapshots.
    #[arg(allow_negative_numbers = true, long, default_value_t = 0.1)]
    pub snapshot_interval: f64,
    /// The run directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an earlier run in --out.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub ckpt: CheckpointArgs,
}

#[derive(Args)]
pub struct StandingWaveArgs {
    /// Reynolds number Re = H√(gH)/ν.
    #[arg(allow_negative_numbers = true, long)]
    pub re: f64,
    /// Amplitude ε = 2A/L.
    #[arg(allow_negative_numbers = true, long)]
    pub eps: f64,
    /// Resolution H/Δx.
    #[arg(long)]
    pub resolution: usize,
    /// End time in T_lin (default: the paper's t_f for that Re).
    #[arg(allow_negative_numbers = true, long = "t-end")]
    pub t_end: Option<f64>,
    /// Initial fields: the damped normal mode (IC-N) or the irrotational start (IC-I).
    #[arg(long, value_enum, default_value = "normal-mode")]
    pub init: InitArg,
    /// Speed of sound in √(gH).
    #[arg(allow_negative_numbers = true, long, default_value_t = 10.0)]
    pub c0: f64,
    /// h/Δx.
    #[arg(allow_negative_numbers = true, long, default_value_t = 2.8)]
    pub h_over_dx: f64,
    /// Acoustic Courant number C_a (docs/theory.md §4.3).
    #[arg(allow_negative_numbers = true, long, default_value_t = TimeStepControl::default().courant_acoustic)]
    pub courant_acoustic: f64,
    /// Viscous Courant number C_ν.
    #[arg(allow_negative_numbers = true, long, default_value_t = TimeStepControl::default().courant_viscous)]
    pub courant_viscous: f64,
    /// Force Courant number C_f.
    #[arg(allow_negative_numbers = true, long, default_value_t = TimeStepControl::default().courant_force)]
    pub courant_force: f64,
    /// Energy rows per T_lin.
    #[arg(allow_negative_numbers = true, long, default_value_t = 100.0)]
    pub energy_per_period: f64,
    /// Snapshot interval in T_lin (0: first and last only).
    #[arg(allow_negative_numbers = true, long, default_value_t = 0.25)]
    pub snapshot_every: f64,
    /// Write the case as TOML to this file (and do not run unless --run is given too).
    #[arg(long)]
    pub write_case: Option<PathBuf>,
    /// With --write-case: also run it.
    #[arg(long)]
    pub run: bool,
    #[command(flatten)]
    pub out: OutArgs,
}

/// How the standing wave is started (the library's [`InitKind`]).
#[derive(Clone, Copy, ValueEnum)]
pub enum InitArg {
    /// IC-N: the damped normal mode, with its surface vorticity layer at t = 0 (default).
    NormalMode,
    /// IC-I: the irrotational start.
    Irrotational,
}

impl From<InitArg> for InitKind {
    fn from(a: InitArg) -> Self {
        match a {
            InitArg::NormalMode => InitKind::NormalMode,
            InitArg::Irrotational => InitKind::Irrotational,
        }
    }
}

/// Which independent method computes the linear reference (the library's [`Method`]).
#[derive(Clone, Copy, ValueEnum)]
pub enum MethodArg {
    /// Laplace transform exact in y (Bromwich inversion for IC-I, exact mode evolution for IC-N).
    Laplace,
    /// Chebyshev collocation in y with exact exponential time stepping.
    Chebyshev,
}

impl From<MethodArg> for Method {
    fn from(a: MethodArg) -> Self {
        match a {
            MethodArg::Laplace => Method::Laplace,
            MethodArg::Chebyshev => Method::Chebyshev,
        }
    }
}
