//! `sph-energy` command-line interface: a thin layer over the library.

use anyhow::{Context, Result, bail};
use clap::ValueEnum;
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use sph_energy::analytic::InitKind;
use sph_energy::analytic::Method;
use sph_energy::apps::standing_wave::StandingWave;
use sph_energy::case::Case;
use sph_energy::integrator::TimeStepControl;
use sph_energy::lanes::SimdForm;
use sph_energy::records::Summary;
use sph_energy::run::{CheckpointEvery, Observer, Progress, RunConfig, RunError, resume, run};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "sph-energy",
    version,
    about = "WCSPH for viscous free-surface flows with a verified energy decomposition"
)]
struct Cli {
    /// Worker threads for every command (default: all cores).
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case file (TOML).
    Run {
        /// The case file.
        case: PathBuf,
        #[command(flatten)]
        out: OutArgs,
    },
    /// The paper's viscous standing wave (§V): build, optionally write as TOML, and run.
    StandingWave(StandingWaveArgs),
    /// The linear viscous reference solution (E_K, E_P, E_M, ΔE_ω, ΔE_FS divided by E_M0; t in
    /// √(H/g)), by either of two independent methods.
    Analytic(AnalyticArgs),
    /// The paper's matrix Re × ε (or a subset, or a matrix file) at one resolution, each run in its
    /// own directory; completed runs of the same case are skipped (resume).
    Sweep(SweepArgs),
    /// Table I, the figures and report.md/report.html of a sweep directory (into DIR/report/).
    Report {
        /// The sweep directory.
        dir: PathBuf,
    },
    /// Measure the solver's throughput on the standing wave (pair interactions per second).
    Bench(BenchArgs),
    /// Plots of one run (into RUN_DIR/plots/).
    Plot {
        /// The run directory.
        dir: PathBuf,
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
struct OutArgs {
    /// Output directory (default: runs/<case-name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Do not write VTU snapshots.
    #[arg(long)]
    no_snapshots: bool,
    /// Do not evaluate the dissipation decomposition (MLS gradients, free surface) at the energy
    /// rows; the simulated particles are bitwise the same either way.
    #[arg(long)]
    no_decomposition: bool,
    #[command(flatten)]
    ckpt: CheckpointArgs,
}

#[derive(Args, Clone)]
struct CheckpointArgs {
    /// Write RUN_DIR/checkpoint.bin every INTERVAL: a simulated time (`0.5`) or a wall-clock
    /// time (`90s`, `10m`, `2h`). A checkpoint is also written on SIGINT/SIGTERM and when a
    /// health check stops the run.
    #[arg(long, value_name = "INTERVAL")]
    checkpoint_every: Option<CheckpointEvery>,
}

#[derive(Args)]
struct BenchArgs {
    /// Resolution H/Δx of the standing wave (Re = 125, ε = 0.1).
    #[arg(long, default_value_t = 100)]
    resolution: usize,
    /// RK4 steps to time (after 2 warm-up steps).
    #[arg(long, default_value_t = 40)]
    steps: usize,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Also time the same steps with an unordered (parallel tree) reduction of the powers, which
    /// is not bitwise reproducible across thread counts, and report the cost of determinism.
    #[arg(long)]
    determinism: bool,
    /// Also time the energy-decomposition diagnostics (MLS gradients, free-surface detection,
    /// dissipation powers) on the final state, and the share of a run's wall time they take at
    /// the case's default energy interval.
    #[arg(long)]
    diagnostics: bool,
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
    scaling: Option<usize>,
}

#[derive(Args)]
struct SweepArgs {
    /// Matrix file (TOML: re = [...], eps = [...], resolution, init, t_end, snapshot_every);
    /// overrides the other matrix options.
    #[arg(long)]
    matrix: Option<PathBuf>,
    /// Resolution H/Δx.
    #[arg(long, default_value_t = 50)]
    resolution: usize,
    /// Reynolds numbers (comma separated; default the paper's five).
    #[arg(long, value_delimiter = ',')]
    re: Option<Vec<f64>>,
    /// Amplitudes ε (comma separated; default the paper's four).
    #[arg(long, value_delimiter = ',')]
    eps: Option<Vec<f64>>,
    /// Initial fields.
    #[arg(long, value_enum, default_value = "normal-mode")]
    init: InitArg,
    /// End time of every run in T_lin (default: the paper's t_f of each Re).
    #[arg(long = "t-end")]
    t_end: Option<f64>,
    /// Snapshot interval in T_lin.
    #[arg(long, default_value_t = 0.25)]
    snapshot_every: f64,
    /// Output directory (default runs/sweep-N<resolution>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// List the runs (index, parameters, state) and exit.
    #[arg(long)]
    list: bool,
    /// Run only the run with this index (for job arrays: SLURM --array, GNU parallel).
    #[arg(long)]
    only: Option<usize>,
    #[command(flatten)]
    ckpt: CheckpointArgs,
}

#[derive(Args)]
struct AnalyticArgs {
    /// Reynolds number Re = H√(gH)/ν.
    #[arg(long)]
    re: f64,
    /// kH (the paper: 2π, L = H).
    #[arg(long, default_value_t = 2.0 * std::f64::consts::PI)]
    kh: f64,
    /// Initial fields.
    #[arg(long, value_enum, default_value = "normal-mode")]
    init: InitArg,
    /// End time in T_lin (default: the paper's t_f for that Re).
    #[arg(long = "t-end")]
    t_end: Option<f64>,
    /// Output samples per T_lin.
    #[arg(long, default_value_t = 200.0)]
    samples_per_period: f64,
    /// Method: Laplace transform exact in y, or Chebyshev collocation.
    #[arg(long, value_enum, default_value = "laplace")]
    method: MethodArg,
    /// Output CSV file.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args)]
struct StandingWaveArgs {
    /// Reynolds number Re = H√(gH)/ν.
    #[arg(long)]
    re: f64,
    /// Amplitude ε = 2A/L.
    #[arg(long)]
    eps: f64,
    /// Resolution H/Δx.
    #[arg(long)]
    resolution: usize,
    /// End time in T_lin (default: the paper's t_f for that Re).
    #[arg(long = "t-end")]
    t_end: Option<f64>,
    /// Initial fields: the damped normal mode (IC-N) or the irrotational start (IC-I).
    #[arg(long, value_enum, default_value = "normal-mode")]
    init: InitArg,
    /// Speed of sound in √(gH).
    #[arg(long, default_value_t = 10.0)]
    c0: f64,
    /// h/Δx.
    #[arg(long, default_value_t = 2.8)]
    h_over_dx: f64,
    /// Acoustic Courant number C_a (spec §4.3).
    #[arg(long, default_value_t = TimeStepControl::default().courant_acoustic)]
    courant_acoustic: f64,
    /// Viscous Courant number C_ν.
    #[arg(long, default_value_t = TimeStepControl::default().courant_viscous)]
    courant_viscous: f64,
    /// Force Courant number C_f.
    #[arg(long, default_value_t = TimeStepControl::default().courant_force)]
    courant_force: f64,
    /// Energy rows per T_lin.
    #[arg(long, default_value_t = 100.0)]
    energy_per_period: f64,
    /// Snapshot interval in T_lin (0: first and last only).
    #[arg(long, default_value_t = 0.25)]
    snapshot_every: f64,
    /// Write the case as TOML to this file (and do not run unless --run is given too).
    #[arg(long)]
    write_case: Option<PathBuf>,
    /// With --write-case: also run it.
    #[arg(long)]
    run: bool,
    #[command(flatten)]
    out: OutArgs,
}

/// How the standing wave is started (the library's [`InitKind`]).
#[derive(Clone, Copy, ValueEnum)]
enum InitArg {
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
enum MethodArg {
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

/// Progress as a bar on a terminal, as plain log lines otherwise.
struct CliProgress {
    bar: Option<ProgressBar>,
    last_log: Instant,
    next_fraction: f64,
}

impl CliProgress {
    fn new(t_end: f64) -> Self {
        let bar = if std::io::stderr().is_terminal() {
            let b = ProgressBar::new(1000);
            b.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:40}] {percent:>3}% ETA {eta} {msg}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            let _ = t_end;
            Some(b)
        } else {
            None
        };
        Self {
            bar,
            last_log: Instant::now(),
            next_fraction: 0.1,
        }
    }
}

impl Observer for CliProgress {
    fn warn(&mut self, message: &str) {
        let line = format!("[sph-energy] warning: {message}");
        match &self.bar {
            Some(b) => b.println(line),
            None => eprintln!("{line}"),
        }
    }

    fn progress(&mut self, p: &Progress) {
        let frac = (p.t / p.t_end).clamp(0.0, 1.0);
        let rate = p.step as f64 / p.wall_seconds.max(1e-9);
        if let Some(b) = &self.bar {
            b.set_position((frac * 1000.0) as u64);
            b.set_message(format!(
                "t = {:.4}/{:.4}, step {}, {:.1} steps/s, residual {:.2e}",
                p.t, p.t_end, p.step, rate, p.residual
            ));
        } else if frac >= self.next_fraction || self.last_log.elapsed().as_secs() >= 30 {
            let eta = if frac > 0.0 {
                p.wall_seconds * (1.0 - frac) / frac
            } else {
                0.0
            };
            eprintln!(
                "[sph-energy] t = {:.4}/{:.4} ({:.0} %), step {}, dt = {:.3e}, {:.1} steps/s, residual {:.2e}, ETA {:.0} s",
                p.t,
                p.t_end,
                100.0 * frac,
                p.step,
                p.dt,
                rate,
                p.residual,
                eta
            );
            self.last_log = Instant::now();
            while self.next_fraction <= frac {
                self.next_fraction += 0.1;
            }
        }
    }
}

/// The instruction-set form of the vectorised passes: the widest the CPU has, or the baseline
/// when the environment variable `SPH_ENERGY_SIMD` is `sse2` (both give bitwise the same
/// results).
fn simd_form() -> SimdForm {
    match std::env::var("SPH_ENERGY_SIMD") {
        Ok(v) if v == "sse2" => SimdForm::Baseline,
        _ => SimdForm::Auto,
    }
}

/// A flag raised by SIGINT or SIGTERM: the run stops at the end of the step with a checkpoint.
fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&flag))
            .context("installing the SIGINT/SIGTERM handler")?;
    }
    Ok(flag)
}

fn report_done(dir: &std::path::Path, summary: &Summary) {
    eprintln!(
        "[sph-energy] done: {} particles, {} steps in {:.1} s ({:.3e} particle-steps/s, {:.3e} pairs/s, {:.1} neighbours); max |residual| = {:.3e} (IV.33), {:.3e} (IV.32); E_M0 = {:.6e}",
        summary.particles,
        summary.steps,
        summary.wall_seconds,
        summary.particle_steps_per_second,
        summary.pair_interactions_per_second,
        summary.mean_neighbours,
        summary.max_abs_residual,
        summary.max_abs_residual_internal,
        summary.e_m0
    );
    for w in &summary.warnings {
        eprintln!("[sph-energy] health warning: {w}");
    }
    println!("{}", dir.join("summary.json").display());
}

fn execute(case: &Case, out: &OutArgs) -> Result<Summary> {
    let dir = out
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&case.name));
    eprintln!(
        "[sph-energy] case {} → {} ({} threads)",
        case.name,
        dir.display(),
        rayon::current_num_threads()
    );
    let mut obs = CliProgress::new(case.time.t_end);
    let cfg = RunConfig {
        snapshots: !out.no_snapshots,
        decomposition: !out.no_decomposition,
        checkpoint_every: out.ckpt.checkpoint_every,
        interrupt: Some(interrupt_flag()?),
        simd: simd_form(),
        ..RunConfig::new(dir.clone())
    };
    let result = run(case, &cfg, &mut obs);
    if let Some(b) = &obs.bar {
        b.finish_and_clear();
    }
    let summary = result.with_context(|| format!("run {}", case.name))?;
    report_done(&dir, &summary);
    Ok(summary)
}

fn resume_run(dir: &std::path::Path, ckpt: &CheckpointArgs) -> Result<Summary> {
    let (t, step, snapshots, decomposition) = sph_energy::run::checkpoint_options(dir)
        .with_context(|| format!("resume {}", dir.display()))?;
    let case = Case::from_file(&dir.join("case.toml"))
        .with_context(|| format!("resume {}", dir.display()))?;
    eprintln!(
        "[sph-energy] resuming {} from step {step}, t = {t} (of {}) ({} threads)",
        dir.display(),
        case.time.t_end,
        rayon::current_num_threads()
    );
    let cfg = RunConfig {
        snapshots,
        decomposition,
        checkpoint_every: ckpt.checkpoint_every,
        interrupt: Some(interrupt_flag()?),
        simd: simd_form(),
        ..RunConfig::new(dir)
    };
    let mut obs = CliProgress::new(case.time.t_end);
    let result = resume(dir, &cfg, &mut obs);
    if let Some(b) = &obs.bar {
        b.finish_and_clear();
    }
    let summary = result.with_context(|| format!("resume {}", dir.display()))?;
    report_done(dir, &summary);
    Ok(summary)
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    match real_main(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let code = e.downcast_ref::<RunError>().map_or(1, RunError::exit_code);
            std::process::ExitCode::from(code)
        }
    }
}

fn real_main(cli: Cli) -> Result<()> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = cli.threads {
        if n == 0 {
            bail!("--threads must be at least 1");
        }
        pool = pool.num_threads(n);
    }
    // The command runs on a worker of the pool: the parallel loops of a step are then forked from
    // inside the pool, not injected from outside and waited for (a sleep and a wake-up of the
    // calling thread per loop otherwise).
    let pool = pool.build().context("setting up the thread pool")?;
    pool.install(|| dispatch(cli))
}

fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run { case, out } => {
            let c = Case::from_file(&case)?;
            c.build()?; // validate before creating any output
            execute(&c, &out)?;
        }
        Command::Sweep(a) => sweep(a)?,
        Command::Bench(a) => bench(a)?,
        Command::Report { dir } => {
            let files = sph_energy_plots::report::report(&dir)
                .with_context(|| format!("report {}", dir.display()))?;
            eprintln!(
                "[sph-energy] report: {} files in {}",
                files.len(),
                dir.join("report").display()
            );
            println!("{}", dir.join("report/report.md").display());
        }
        Command::Plot { dir } => {
            let files = sph_energy_plots::report::plot_run(&dir)
                .with_context(|| format!("plot {}", dir.display()))?;
            for f in files {
                println!("{}", f.display());
            }
        }
        Command::Analytic(a) => {
            if !(a.re.is_finite() && a.re > 0.0) {
                bail!("--re = {}: must be a positive number", a.re);
            }
            if !(a.kh.is_finite() && a.kh > 0.0) {
                bail!("--kh = {}: must be a positive number", a.kh);
            }
            if !(a.samples_per_period.is_finite() && a.samples_per_period >= 1.0) {
                bail!(
                    "--samples-per-period = {}: must be at least 1",
                    a.samples_per_period
                );
            }
            let tl = sph_energy::analytic::t_lin(1.0, a.kh, 1.0);
            let tf = match a.t_end {
                Some(t) if t.is_finite() && t > 0.0 => t,
                Some(t) => bail!("--t-end = {t}: must be a positive number of T_lin"),
                None => sph_energy::apps::standing_wave::default_t_final_over_t_lin(a.re, a.kh)?,
            };
            let steps = (tf * a.samples_per_period).round().max(1.0) as usize;
            let dt = tf * tl / steps as f64;
            let start = Instant::now();
            let series = sph_energy::analytic::reference(
                a.re,
                a.kh,
                a.init.into(),
                a.method.into(),
                dt,
                steps,
            )?;
            series
                .write_csv(&a.out)
                .with_context(|| format!("writing {}", a.out.display()))?;
            let n = series.len() - 1;
            eprintln!(
                "[sph-energy] {:?} {:?} Re = {}: {} samples to t = {:.4} ({} T_lin) in {:.2} s; E_M(t_f) = {:.6e}, dE_omega(t_f) = {:.6e}, dE_FS(t_f) = {:.6e} → {}",
                Method::from(a.method),
                InitKind::from(a.init),
                a.re,
                n + 1,
                series.t[n],
                tf,
                start.elapsed().as_secs_f64(),
                series.e_m[n],
                series.de_omega[n],
                series.de_fs[n],
                a.out.display()
            );
        }
        Command::Resume { dir, ckpt } => {
            resume_run(&dir, &ckpt)?;
        }
        Command::Analyse { dir } => {
            let rows = sph_energy::analyse::analyse(&dir)
                .with_context(|| format!("analyse {}", dir.display()))?;
            eprintln!(
                "[sph-energy] {} snapshots analysed → {}",
                rows.len(),
                dir.join("decomposition.csv").display()
            );
            if let Some(r) = rows.last() {
                eprintln!(
                    "[sph-energy] t = {:.4}: dE_omega = {:.4e}, dE_FS_mls = {:.4e}, dE_FS_sub = {:.4e}, dE_DB = {:.4e}",
                    r.t, r.de_omega, r.de_fs_mls, r.de_fs_sub, r.de_db
                );
            }
        }
        Command::StandingWave(a) => {
            let mut sw = StandingWave::new(a.re, a.eps, a.resolution);
            sw.init = a.init.into();
            sw.t_end_over_t_lin = a.t_end;
            sw.c0 = a.c0;
            sw.h_over_dx = a.h_over_dx;
            sw.energy_per_t_lin = a.energy_per_period;
            sw.snapshot_every_t_lin = a.snapshot_every;
            sw.control = TimeStepControl {
                courant_acoustic: a.courant_acoustic,
                courant_viscous: a.courant_viscous,
                courant_force: a.courant_force,
            };
            let case = sw.case()?;
            case.build()?;
            if let Some(path) = &a.write_case {
                sph_energy::output::atomic_write(path, case.to_toml().as_bytes())
                    .with_context(|| format!("writing {}", path.display()))?;
                eprintln!("[sph-energy] wrote {}", path.display());
                if !a.run {
                    return Ok(());
                }
            }
            execute(&case, &a.out)?;
        }
    }
    Ok(())
}

fn sweep(a: SweepArgs) -> Result<()> {
    use sph_energy::apps::standing_wave::sweep::{
        Matrix, RunState, execute, runs, state, write_matrix,
    };
    let matrix = match &a.matrix {
        Some(f) => {
            let text = std::fs::read_to_string(f)
                .with_context(|| format!("reading matrix file {}", f.display()))?;
            toml::from_str::<Matrix>(&text)
                .with_context(|| format!("matrix file {}", f.display()))?
        }
        None => {
            let mut m = Matrix::paper(a.resolution);
            if let Some(re) = a.re {
                m.re = re;
            }
            if let Some(eps) = a.eps {
                m.eps = eps;
            }
            m.init = a.init.into();
            m.t_end = a.t_end;
            m.snapshot_every = a.snapshot_every;
            m
        }
    };
    let root = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("runs/sweep-N{}", matrix.resolution)));
    let specs = runs(&matrix, &root)?;
    if a.list {
        println!("index\tRe\teps\tresolution\tt_end\tstate\tdir");
        for s in &specs {
            println!(
                "{}\t{}\t{}\t{}\t{:.4}\t{:?}\t{}",
                s.index,
                s.re,
                s.eps,
                matrix.resolution,
                s.case.time.t_end,
                state(s),
                s.dir.display()
            );
        }
        return Ok(());
    }
    let selected: Vec<_> = match a.only {
        Some(i) => {
            let Some(s) = specs.get(i) else {
                bail!(
                    "--only {i}: the matrix has {} runs (0 to {})",
                    specs.len(),
                    specs.len() - 1
                );
            };
            vec![s.clone()]
        }
        None => specs.clone(),
    };
    write_matrix(&matrix, &root).with_context(|| format!("writing {}", root.display()))?;
    // cost model for the ETA: simulated time (the time step is the same rule for every run)
    let total: f64 = selected
        .iter()
        .filter(|s| state(s) != RunState::Completed)
        .map(|s| s.case.time.t_end)
        .sum();
    let template = RunConfig {
        checkpoint_every: a.ckpt.checkpoint_every,
        interrupt: Some(interrupt_flag()?),
        simd: simd_form(),
        ..RunConfig::new(&root)
    };
    let start = Instant::now();
    let mut done = 0.0;
    for (k, s) in selected.iter().enumerate() {
        let tag = format!(
            "[{}/{}] Re = {}, ε = {}",
            k + 1,
            selected.len(),
            s.re,
            s.eps
        );
        if state(s) == RunState::Completed {
            eprintln!("[sph-energy] {tag}: completed, skipped");
            continue;
        }
        eprintln!("[sph-energy] {tag}: running → {}", s.dir.display());
        let mut obs = CliProgress::new(s.case.time.t_end);
        let summary =
            execute(s, &template, &mut obs).with_context(|| format!("run {}", s.dir.display()))?;
        if let Some(b) = &obs.bar {
            b.finish_and_clear();
        }
        done += s.case.time.t_end;
        let elapsed = start.elapsed().as_secs_f64();
        let eta = if done > 0.0 {
            elapsed * (total - done) / done
        } else {
            0.0
        };
        if let Some(sm) = summary {
            eprintln!(
                "[sph-energy] {tag}: done in {:.1} s, max |residual| {:.2e}; sweep {:.0} % of the work, elapsed {:.0} s, ETA {:.0} s",
                sm.wall_seconds,
                sm.max_abs_residual,
                100.0 * done / total.max(1e-300),
                elapsed,
                eta
            );
        }
    }
    println!("{}", root.display());
    Ok(())
}

/// Peak resident set size of this process (Linux: VmHWM of /proc/self/status).
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Private floating-point work for `bench --scaling`'s machine reference: four independent
/// chains of a square root and a division per iteration (the pair pass's limiting operations),
/// on registers only.
fn machine_reference_work(seed: f64, iterations: usize) -> f64 {
    let mut a = [seed, seed + 0.1, seed + 0.2, seed + 0.3];
    let mut s = [0.0f64; 4];
    for _ in 0..iterations {
        for l in 0..4 {
            s[l] += 1.0 / (a[l] * a[l] + 1.0).sqrt();
            a[l] = a[l] * 0.999_999 + 1e-7;
        }
    }
    s.iter().sum()
}

/// (min, median, max) of a non-empty list.
fn spread(v: &[f64]) -> (f64, f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let med = if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    };
    (s[0], med, s[n - 1])
}

fn bench(a: BenchArgs) -> Result<()> {
    use sph_energy::integrator::Rk4;
    use sph_energy::particles::State;
    use sph_energy::scheme::{Reduction, Workspace};
    if a.steps == 0 {
        bail!("--steps must be at least 1");
    }
    let case = StandingWave::new(125.0, 0.1, a.resolution).case()?;
    let mut setup = case.build()?;
    setup.scheme.simd = simd_form();
    let mut state = setup.state.clone();
    let mut ws = Workspace::default();
    let mut rk = Rk4::default();
    for _ in 0..2 {
        rk.step(
            &setup.scheme,
            &mut ws,
            &mut state,
            &setup.control,
            f64::INFINITY,
        )?;
    }
    // the same steps from the same state, timed with either reduction
    let start_state = state.clone();
    let mut measure = |scheme: &sph_energy::scheme::Scheme| -> Result<(f64, u64, State, f64)> {
        let mut s = start_state.clone();
        let start = Instant::now();
        let (mut pairs, mut dt) = (0u64, 0.0);
        for _ in 0..a.steps {
            let info = rk.step(scheme, &mut ws, &mut s, &setup.control, f64::INFINITY)?;
            pairs += info.pairs;
            dt = info.dt;
        }
        Ok((start.elapsed().as_secs_f64(), pairs, s, dt))
    };
    let (wall, pairs, state, dt) = measure(&setup.scheme)?;
    let mut diagnostics = serde_json::Value::Null;
    if a.diagnostics {
        use sph_energy::diagnostics::dissipation::{Convention, Diagnostics};
        let mut diag = Diagnostics::default();
        diag.evaluate(&setup.scheme, &state, Convention::Standard)?; // warm-up
        let reps = (a.steps / 4).max(3);
        let mut times = Vec::with_capacity(reps);
        for _ in 0..reps {
            let start = Instant::now();
            diag.evaluate(&setup.scheme, &state, Convention::Standard)?;
            times.push(start.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        let per_eval = times[times.len() / 2];
        let per_step = wall / a.steps as f64;
        // a run lands on every energy row, so a row takes ceil(interval / dt) steps
        let steps_per_row = (case.time.energy_interval / dt).ceil();
        diagnostics = serde_json::json!({
            "evaluations": reps,
            "median_seconds_per_evaluation": per_eval,
            "rhs_evaluations_equivalent": per_eval / (per_step / 4.0),
            "energy_interval": case.time.energy_interval,
            "steps_per_energy_row": steps_per_row,
            "added_wall_time_fraction": per_eval / (steps_per_row * per_step),
        });
    }
    let mut determinism = serde_json::Value::Null;
    if a.determinism {
        // alternate the two, best of two rounds each, to keep the machine's noise out
        let mut ordered = wall;
        let mut unordered = f64::INFINITY;
        let mut identical = true;
        for round in 0..2 {
            setup.scheme.reduction = Reduction::Unordered;
            let (w, _, s, _) = measure(&setup.scheme)?;
            unordered = unordered.min(w);
            identical &= s == state;
            setup.scheme.reduction = Reduction::Ordered;
            if round == 0 {
                ordered = ordered.min(measure(&setup.scheme)?.0);
            }
        }
        determinism = serde_json::json!({
            "ordered_wall_seconds": ordered,
            "unordered_wall_seconds": unordered,
            "throughput_ratio_ordered_over_unordered": unordered / ordered,
            "unordered_result_bitwise_equal": identical,
        });
    }
    let mut scaling = serde_json::Value::Null;
    if let Some(rounds) = a.scaling {
        let threads = rayon::current_num_threads();
        if rounds == 0 {
            bail!("--scaling needs at least 1 round");
        }
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .context("setting up the one-thread pool for --scaling")?;
        // The machine's own two-thread capacity in the same seconds: private floating-point
        // work (no shared data), timed around each round's steps. On a shared virtual machine
        // it moves between rounds (the vCPUs share their physical cores with other guests).
        let unit = {
            let start = Instant::now();
            std::hint::black_box(machine_reference_work(1.0, 100_000));
            // a one-thread reference of about a quarter of the one-thread steps (≈ threads ×
            // the timed run's wall time), at least 20 ms
            let per = start.elapsed().as_secs_f64() / 100_000.0;
            let one_thread_steps = threads as f64 * wall;
            ((0.25 * one_thread_steps).max(0.02) / (threads as f64 * per)).ceil() as usize
        };
        let reference = |on_one: bool| -> f64 {
            let start = Instant::now();
            if on_one {
                one.install(|| {
                    for t in 0..threads {
                        std::hint::black_box(machine_reference_work(t as f64, unit));
                    }
                });
            } else {
                rayon::broadcast(|ctx| {
                    std::hint::black_box(machine_reference_work(ctx.index() as f64, unit));
                });
            }
            start.elapsed().as_secs_f64()
        };
        // The workload's own reference: the same one-thread steps run at once on every thread,
        // each on its own one-thread pool, copy of the state and workspace (no shared data, no
        // synchronisation): what the machine gives `threads` threads of exactly this work
        // (caches, memory bandwidth, clock and the hypervisor's placement included). Its wall
        // time is that of the last to finish; the workspaces are warmed by one step first.
        let pools: Vec<rayon::ThreadPool> = (0..threads)
            .map(|_| rayon::ThreadPoolBuilder::new().num_threads(1).build())
            .collect::<Result<_, _>>()
            .context("setting up the one-thread pools for --scaling")?;
        let mut copies: Vec<(Workspace, Rk4)> = Vec::with_capacity(threads);
        for p in &pools {
            let (mut w, mut r, mut s) = (Workspace::default(), Rk4::default(), start_state.clone());
            p.install(|| r.step(&setup.scheme, &mut w, &mut s, &setup.control, f64::INFINITY))?;
            copies.push((w, r));
        }
        let (scheme, control, steps) = (&setup.scheme, &setup.control, a.steps);
        let (start_ref, end_ref) = (&start_state, &state);
        let co_run = |copies: &mut Vec<(Workspace, Rk4)>| -> Result<(f64, bool)> {
            let go = std::sync::Barrier::new(threads);
            let walls: Vec<Result<(f64, bool)>> = std::thread::scope(|sc| {
                let handles: Vec<_> = copies
                    .iter_mut()
                    .zip(&pools)
                    .map(|((w, r), p)| {
                        let go = &go;
                        sc.spawn(move || {
                            p.install(|| -> Result<(f64, bool)> {
                                let mut s = start_ref.clone();
                                go.wait();
                                let t0 = Instant::now();
                                for _ in 0..steps {
                                    r.step(scheme, w, &mut s, control, f64::INFINITY)?;
                                }
                                Ok((t0.elapsed().as_secs_f64(), s == *end_ref))
                            })
                        })
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| {
                        h.join()
                            .unwrap_or_else(|_| Err(anyhow::anyhow!("a co-run thread panicked")))
                    })
                    .collect()
            });
            let (mut wall, mut same) = (0.0f64, true);
            for w in walls {
                let (t, s) = w?;
                wall = wall.max(t);
                same &= s;
            }
            Ok((wall, same))
        };
        let (mut effs, mut t1s, mut tns) = (Vec::new(), Vec::new(), Vec::new());
        let (mut machine, mut relative) = (Vec::new(), Vec::new());
        let (mut workload, mut to_workload, mut tcos) = (Vec::new(), Vec::new(), Vec::new());
        let mut identical = true;
        for round in 0..rounds {
            let mut timed = |which: usize| -> Result<f64> {
                let (w, s) = match which {
                    0 => {
                        let (w, _, s, _) = one.install(|| measure(&setup.scheme))?;
                        (w, s == state)
                    }
                    1 => {
                        let (w, _, s, _) = measure(&setup.scheme)?;
                        (w, s == state)
                    }
                    _ => co_run(&mut copies)?,
                };
                identical &= s;
                Ok(w)
            };
            // one thread, all threads, the co-run (or the reverse), between the references
            let (t1, tn, tco, r1, rn) = if round % 2 == 0 {
                let r1 = reference(true);
                let t1 = timed(0)?;
                let tn = timed(1)?;
                let tco = timed(2)?;
                (t1, tn, tco, r1, reference(false))
            } else {
                let rn = reference(false);
                let tco = timed(2)?;
                let tn = timed(1)?;
                let t1 = timed(0)?;
                (t1, tn, tco, reference(true), rn)
            };
            let (e, m) = (t1 / (threads as f64 * tn), r1 / (threads as f64 * rn));
            // the co-run does `threads` times the one-thread work on `threads` threads
            let w = t1 / tco;
            effs.push(e);
            machine.push(m);
            relative.push(e / m);
            workload.push(w);
            to_workload.push(e / w);
            t1s.push(t1);
            tns.push(tn);
            tcos.push(tco);
        }
        let (s1, sn): (f64, f64) = (t1s.iter().sum(), tns.iter().sum());
        let (lo, med, hi) = spread(&effs);
        let (mlo, mmed, mhi) = spread(&machine);
        let (rlo, rmed, rhi) = spread(&relative);
        let (wlo, wmed, whi) = spread(&workload);
        let (xlo, xmed, xhi) = spread(&to_workload);
        scaling = serde_json::json!({
            "rounds": rounds,
            "threads": threads,
            "efficiency_median": med,
            "efficiency_min": lo,
            "efficiency_max": hi,
            "efficiency_of_totals": s1 / (threads as f64 * sn),
            "efficiencies": effs,
            "one_thread_wall_seconds": t1s,
            "threads_wall_seconds": tns,
            "machine_efficiency_median": mmed,
            "machine_efficiency_min": mlo,
            "machine_efficiency_max": mhi,
            "machine_efficiencies": machine,
            "relative_efficiency_median": rmed,
            "relative_efficiency_min": rlo,
            "relative_efficiency_max": rhi,
            "co_run_wall_seconds": tcos,
            "workload_efficiencies": workload,
            "workload_efficiency_median": wmed,
            "workload_efficiency_min": wlo,
            "workload_efficiency_max": whi,
            "efficiency_relative_to_workload_median": xmed,
            "efficiency_relative_to_workload_min": xlo,
            "efficiency_relative_to_workload_max": xhi,
            "bitwise_equal": identical,
        });
        if !identical {
            bail!(
                "--scaling: the one-thread and {threads}-thread steps gave different states (the scheme must be bitwise independent of the thread count)"
            );
        }
    }
    let n = state.len();
    let rhs = 4 * a.steps;
    let peak_rss = peak_rss_bytes();
    let out = serde_json::json!({
        "case": case.name,
        "particles": n,
        "ghosts": ws.ghosts.len(),
        "mean_neighbours": pairs as f64 / (rhs as f64 * n as f64),
        "rhs_evaluations": rhs,
        "steps": a.steps,
        "wall_seconds": wall,
        "pair_interactions_per_second": pairs as f64 / wall,
        "particle_steps_per_second": (n * a.steps) as f64 / wall,
        "threads": rayon::current_num_threads(),
        "profile": if cfg!(debug_assertions) { "debug" } else { "release" },
        "simd": setup.scheme.simd.name(),
        "determinism": determinism,
        "diagnostics": diagnostics,
        "scaling": scaling,
        "peak_rss_bytes": peak_rss,
        "peak_rss_bytes_per_particle": peak_rss.map(|b| b as f64 / n as f64),
    });
    if a.json {
        println!("{out}");
    } else {
        println!(
            "particles {n} (+{} ghosts), mean neighbours {:.1}, RHS evaluations {rhs}, wall {:.3} s, {:.3e} pair interactions/s, {:.3e} particle-steps/s, {} threads, {} build, {} pair pass",
            ws.ghosts.len(),
            out["mean_neighbours"].as_f64().unwrap_or(0.0),
            wall,
            pairs as f64 / wall,
            (n * a.steps) as f64 / wall,
            rayon::current_num_threads(),
            out["profile"].as_str().unwrap_or(""),
            setup.scheme.simd.name()
        );
        if let Some(b) = peak_rss {
            println!(
                "peak resident memory {:.1} MB ({:.0} bytes per particle, the whole process: state, RK4 stages, neighbour lists, ghosts)",
                b as f64 / 1e6,
                b as f64 / n as f64
            );
        }
        if let Some(d) = out["diagnostics"].as_object() {
            let f = |k: &str| d[k].as_f64().unwrap_or(0.0);
            println!(
                "diagnostics: {:.2} ms per evaluation (median of {}) = {:.2} RHS evaluations; one per energy row of {:.4} s = {} steps: +{:.1} % wall time",
                1e3 * f("median_seconds_per_evaluation"),
                d["evaluations"],
                f("rhs_evaluations_equivalent"),
                f("energy_interval"),
                f("steps_per_energy_row"),
                100.0 * f("added_wall_time_fraction")
            );
        }
        if let Some(d) = out["scaling"].as_object() {
            let f = |k: &str| d[k].as_f64().unwrap_or(0.0);
            println!(
                "scaling: parallel efficiency on {} threads, {} rounds of the same {} steps on 1 and {} threads: median {:.1} % (range {:.1}–{:.1} %, of the summed times {:.1} %); states bitwise equal: {}",
                d["threads"],
                d["rounds"],
                a.steps,
                d["threads"],
                100.0 * f("efficiency_median"),
                100.0 * f("efficiency_min"),
                100.0 * f("efficiency_max"),
                100.0 * f("efficiency_of_totals"),
                d["bitwise_equal"]
            );
            println!(
                "scaling: the machine's own efficiency in the same rounds (private floating-point work per thread): median {:.1} % (range {:.1}–{:.1} %); the steps' efficiency relative to it: median {:.1} % (range {:.1}–{:.1} %)",
                100.0 * f("machine_efficiency_median"),
                100.0 * f("machine_efficiency_min"),
                100.0 * f("machine_efficiency_max"),
                100.0 * f("relative_efficiency_median"),
                100.0 * f("relative_efficiency_min"),
                100.0 * f("relative_efficiency_max"),
            );
            println!(
                "scaling: the same one-thread steps run at once on every thread, each on its own copy (the machine's capacity for this work): efficiency median {:.1} % (range {:.1}–{:.1} %); the steps' efficiency relative to it: median {:.1} % (range {:.1}–{:.1} %)",
                100.0 * f("workload_efficiency_median"),
                100.0 * f("workload_efficiency_min"),
                100.0 * f("workload_efficiency_max"),
                100.0 * f("efficiency_relative_to_workload_median"),
                100.0 * f("efficiency_relative_to_workload_min"),
                100.0 * f("efficiency_relative_to_workload_max"),
            );
        }
        if let Some(d) = out["determinism"].as_object() {
            println!(
                "determinism: ordered reduction {:.3} s, unordered {:.3} s for the same steps: throughput ratio ordered/unordered = {:.4}; unordered result bitwise equal: {}",
                d["ordered_wall_seconds"].as_f64().unwrap_or(0.0),
                d["unordered_wall_seconds"].as_f64().unwrap_or(0.0),
                d["throughput_ratio_ordered_over_unordered"]
                    .as_f64()
                    .unwrap_or(0.0),
                d["unordered_result_bitwise_equal"]
            );
        }
    }
    Ok(())
}
