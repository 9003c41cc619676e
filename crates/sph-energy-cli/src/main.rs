//! `sph-energy` command-line interface: a thin layer over the library.

/// A line on standard output; a closed pipe (`sph-energy … | head`) is not an error of the run.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// A line on standard error, likewise never fatal.
macro_rules! note {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

mod args;
mod bench;
mod progress;
mod runs;
mod sweep;

use anyhow::{Context, Result, bail};
use args::{AnalyticArgs, Cli, Command, Spheric2Args, StandingWaveArgs};
use clap::Parser;
use sph_energy::analytic::{InitKind, Method};
use sph_energy::apps::standing_wave::StandingWave;
use sph_energy::case::Case;
use sph_energy::integrator::TimeStepControl;
use sph_energy::run::RunError;
use std::time::Instant;

#[cfg(feature = "mpi")]
mod ranks;

fn main() -> std::process::ExitCode {
    // A file-size limit (`ulimit -f`) must make a write fail with "File too large", which the
    // run reports and survives, not kill the process by SIGXFSZ: a handler replaces the default
    // action.
    let _ = signal_hook::flag::register(
        signal_hook::consts::SIGXFSZ,
        std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false)),
    );
    let cli = Cli::parse();
    match real_main(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            note!("error: {}", describe(&e));
            let code = e.downcast_ref::<RunError>().map_or(1, RunError::exit_code);
            std::process::ExitCode::from(code)
        }
    }
}

/// Most samples `analytic` writes (six f64 columns each).
const MAX_ANALYTIC_SAMPLES: f64 = 1e7;

/// The error and its causes, each cause once: a cause whose text the message already holds (an
/// OS error quoted by the error that wraps it) is not repeated.
fn describe(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if out.contains(&s) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&s);
    }
    out
}

fn real_main(cli: Cli) -> Result<()> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut threads = cores;
    if let Some(n) = cli.threads {
        if n == 0 {
            bail!("--threads must be at least 1");
        }
        if n > cores {
            note!(
                "[sph-energy] warning: --threads {n} is more than the {cores} cores this process \
                 may use: the threads take turns on them (slower than --threads {cores})"
            );
        }
        pool = pool.num_threads(n);
        threads = n;
    }
    // threads waiting for work between passes only where each has a core of its own
    runs::set_keep_awake(!cli.no_spin && threads <= cores);
    #[cfg(feature = "mpi")]
    if let Some((universe, on_node)) = ranks::universe()? {
        // each rank's share of the node's cores unless --threads says
        if cli.threads.is_none() {
            pool = pool.num_threads((cores / on_node).max(1));
        }
        // MPI is called from this thread only: the passes' loops go to the global pool
        pool.build_global().context("setting up the thread pool")?;
        let comm = sph_energy::comm::Mpi::new(&universe);
        return ranks::dispatch(cli, &comm);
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
            let text = std::fs::read_to_string(&case)
                .with_context(|| format!("reading {}", case.display()))?;
            if sph_energy::case::three_d::is_3d(&text) {
                return run_3d_case(&case, &out, None);
            }
            let c = Case::from_file(&case)?;
            runs::fits(&c)?;
            for line in c.outline_notes() {
                note!("[sph-energy] {line}");
            }
            c.build()?; // validate before creating any output
            runs::execute(&c, &out, None)?;
        }
        Command::Sweep(a) => sweep::sweep(a)?,
        Command::Converge(c) => sweep::converge(c)?,
        Command::Bench(a) => bench::bench(a)?,
        Command::Report { dir, allow_missing } => {
            let r = sph_energy_plots::report(&dir, allow_missing)
                .with_context(|| format!("report {}", dir.display()))?;
            for w in &r.warnings {
                note!("[sph-energy] warning: {w}");
            }
            note!(
                "[sph-energy] report: {} files in {}",
                r.files.len(),
                r.dir.display()
            );
            say!("{}", r.dir.join("report.md").display());
        }
        Command::Plot {
            dir,
            gauge_filter,
            at,
        } => {
            if let Some(w) = gauge_filter
                && !(w.is_finite() && w > 0.0)
            {
                bail!("--gauge-filter {w}: must be a positive time");
            }
            if let Some(t) = at.iter().find(|t| !t.is_finite()) {
                bail!("--at {t}: must be a finite time");
            }
            let opts = sph_energy_plots::run_plots::PlotOptions { gauge_filter, at };
            let files = sph_energy_plots::run_plots::plot_run_with(&dir, opts)
                .with_context(|| format!("plot {}", dir.display()))?;
            for f in files {
                say!("{}", f.display());
            }
        }
        Command::Analytic(a) => analytic(a)?,
        Command::Resume { dir, ckpt } => {
            if is_3d_dir(&dir) {
                return resume_3d(&dir, &ckpt, None);
            }
            runs::resume_run(&dir, &ckpt, None)?;
        }
        Command::Analyse { dir } => analyse(&dir)?,
        Command::StandingWave(a) => standing_wave(a)?,
        Command::Spheric2(a) => spheric2(a)?,
    }
    Ok(())
}

/// `analytic`: the linear reference series of the standing wave.
fn analytic(a: AnalyticArgs) -> Result<()> {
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
    let samples = (tf * a.samples_per_period).round().max(1.0);
    if samples.is_nan() || samples > MAX_ANALYTIC_SAMPLES {
        bail!(
            "--t-end {tf:e} T_lin × --samples-per-period {:e} = {samples:e} samples: at most \
                 {MAX_ANALYTIC_SAMPLES:e}",
            a.samples_per_period
        );
    }
    let steps = samples as usize;
    let dt = tf * tl / steps as f64;
    let start = Instant::now();
    if let Some(parent) = a.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    let series =
        sph_energy::analytic::reference(a.re, a.kh, a.init.into(), a.method.into(), dt, steps)?;
    sph_energy::records::write_reference(&series, &a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    let n = series.len() - 1;
    note!(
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
    Ok(())
}

/// `analyse`: the decomposition of a run from its snapshots.
fn analyse(dir: &std::path::Path) -> Result<()> {
    if is_3d_dir(dir) {
        let rows = sph_energy::analyse::three_d::analyse_3d(dir)
            .with_context(|| format!("analyse {}", dir.display()))?;
        note!(
            "[sph-energy] {} snapshots analysed → {}",
            rows.len(),
            dir.join("decomposition.csv").display()
        );
        if let Some(r) = rows.last() {
            note!(
                "[sph-energy] t = {:.4}: dE_omega = {:.4e}, dE_FS = {:.4e} (surface integral), \
                 dE_FS_sub = {:.4e}, dE_DB = {:.4e}, free surface {:.4} m² ({} particles)",
                r.t,
                r.de_omega,
                r.de_fs,
                r.de_fs_sub,
                r.de_db,
                r.fs_area,
                r.n_surface
            );
        }
        return Ok(());
    }
    let a =
        sph_energy::analyse::analyse(dir).with_context(|| format!("analyse {}", dir.display()))?;
    let rows = &a.rows;
    note!(
        "[sph-energy] {} snapshots analysed → {}",
        rows.len(),
        dir.join("decomposition.csv").display()
    );
    if !a.completed {
        note!(
            "[sph-energy] note: the run did not finish (no completed summary.json): the \
                 analysis ends at its last snapshot, t = {}",
            rows.last().map_or(0.0, |r| r.t)
        );
    }
    if let Some(r) = rows.last() {
        note!(
            "[sph-energy] t = {:.4}: dE_omega = {:.4e}, dE_FS_mls = {:.4e}, dE_FS_sub = {:.4e}, dE_DB = {:.4e}; second order: dE_omega_q = {:.4e}, dE_FS_q = {:.4e}, dE_FS_sub_q = {:.4e}",
            r.t,
            r.dec.de_omega,
            r.dec.de_fs_mls,
            r.dec.de_fs_sub,
            r.de_db,
            r.dec.de_omega_q,
            r.dec.de_fs_q,
            r.dec.de_fs_sub_q
        );
    }
    Ok(())
}

/// `standing-wave`: the paper's case from its parameters, written and/or run.
fn spheric2(a: Spheric2Args) -> Result<()> {
    use sph_energy::apps::spheric2::Spheric2;
    use sph_energy::run::three_d::{Run3d, run_3d};
    let positive = |v: f64, flag: &str| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(anyhow::anyhow!("{flag} = {v}: must be a positive number"))
        }
    };
    if a.per_column < 4 {
        bail!(
            "--per-column = {}: at least 4 particles over the column",
            a.per_column
        );
    }
    if !(a.delta.is_finite() && a.delta >= 0.0) {
        bail!("--delta = {}: must be 0 or positive", a.delta);
    }
    let d = Spheric2::default();
    let case = Spheric2 {
        per_column: a.per_column,
        h_over_dx: positive(a.h_over_dx, "--h-over-dx")?,
        c0: positive(a.c0.unwrap_or(d.c0), "--c0")?,
        delta: a.delta,
    };
    let spec = Run3d {
        t_end: positive(a.t_end, "--t-end")?,
        energy_interval: positive(a.energy_interval, "--energy-interval")?,
        gauge_interval: positive(a.gauge_interval, "--gauge-interval")?,
        snapshot_interval: positive(a.snapshot_interval, "--snapshot-interval")?,
        courant_acoustic: positive(a.courant_acoustic, "--courant-acoustic")?,
        packing: None,
    };
    let opts = options_3d(a.force, &a.ckpt)?;
    let s = run_3d(&case.case(), &spec, &a.out, &opts, &mut |line| {
        eprintln!("{line}")
    })?;
    print_3d(&a.out, &s);
    Ok(())
}

/// A 3D run's checkpoints, with SIGINT/SIGTERM stopping it with one.
fn options_3d(
    force: bool,
    ckpt: &args::CheckpointArgs,
) -> Result<sph_energy::run::three_d::Options3d> {
    Ok(sph_energy::run::three_d::Options3d {
        force,
        checkpoint_every: ckpt.checkpoint_every,
        interrupt: Some(runs::interrupt_flag()?),
        imbalance: runs::imbalance(ckpt.imbalance)?,
    })
}

/// Whether `dir` holds a 3D run (its case.toml has `[domain] y`).
fn is_3d_dir(dir: &std::path::Path) -> bool {
    std::fs::read_to_string(dir.join("case.toml"))
        .is_ok_and(|text| sph_energy::case::three_d::is_3d(&text))
}

/// `resume` of a 3D run directory.
fn resume_3d(
    dir: &std::path::Path,
    ckpt: &args::CheckpointArgs,
    comm: Option<&dyn sph_energy::comm::Comm>,
) -> Result<()> {
    let opts = match options_3d(false, ckpt) {
        Ok(o) => o,
        Err(e) => {
            comm.inspect(|c| sph_energy::run::three_d::abort_followers(*c));
            return Err(e);
        }
    };
    let s =
        sph_energy::run::three_d::resume_3d_on(dir, &opts, comm, &mut |line| eprintln!("{line}"))
            .with_context(|| format!("resume {}", dir.display()))?;
    print_3d(dir, &s);
    Ok(())
}

/// `run` of a 3D case file (its `[domain]` has `y`).
/// `run` of a 3D case file, over the ranks of `comm` where given (rank 0's part).
fn run_3d_case(
    path: &std::path::Path,
    out: &args::OutArgs,
    comm: Option<&dyn sph_energy::comm::Comm>,
) -> Result<()> {
    use sph_energy::case::three_d::Case3d;
    use sph_energy::run::three_d::{Run3d, abort_followers, run_3d_on};
    let read = Case3d::from_file(path)
        .map_err(anyhow::Error::from)
        .and_then(|case| Ok((options_3d(out.force, &out.ckpt)?, case)));
    let (opts, case) = match read {
        Ok(r) => r,
        Err(e) => {
            comm.inspect(|c| abort_followers(*c));
            return Err(e);
        }
    };
    let spec = Run3d::from_case(&case, !out.no_snapshots);
    let dir = out
        .out
        .clone()
        .unwrap_or_else(|| std::path::Path::new("runs").join(&case.name));
    let s = run_3d_on(&case, &spec, &dir, &opts, comm, &mut |line| {
        eprintln!("{line}")
    })?;
    print_3d(&dir, &s);
    Ok(())
}

fn print_3d(out: &std::path::Path, s: &sph_energy::run::three_d::Summary3d) {
    println!(
        "{}: {} particles, {} steps in {:.0} s ({:.3e} pairs/s, peak memory {:.0} MB); max \
         |residual| {:.2e} (IV.33), {:.2e} (IV.32)",
        out.display(),
        s.particles,
        s.steps,
        s.wall_seconds,
        s.pairs_per_second,
        s.peak_memory as f64 / 1e6,
        s.max_residual,
        s.max_residual_internal
    );
    if let Some(d) = &s.ranks {
        println!(
            "  on {} ranks: imbalance max {:.1} % (mean {:.1} %), {} repartitions, rank 0 held {} \
             particles and {} of halo, communication {:.1} s ({:.1} % of its stepping)",
            d.ranks,
            100.0 * d.max_imbalance,
            100.0 * d.mean_imbalance,
            d.repartitions,
            d.own_particles,
            d.halo_particles,
            d.comm_seconds,
            100.0 * d.comm_share
        );
    }
}

fn standing_wave(a: StandingWaveArgs) -> Result<()> {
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
        ..TimeStepControl::default()
    };
    let case = sw.case()?;
    runs::fits(&case)?;
    // the case is the command's: its errors name the flags that set it
    case.build().map_err(|e| {
        e.renamed(
            &[
                ("fluid.c0", "--c0"),
                ("particles.h_over_dx", "--h-over-dx"),
                ("time.courant_acoustic", "--courant-acoustic"),
                ("time.courant_viscous", "--courant-viscous"),
                ("time.courant_force", "--courant-force"),
            ],
            &[(
                "set `health.check_sound_speed = false` to run anyway",
                "raise --c0, or write the case with --write-case FILE, set \
                     `health.check_sound_speed = false` there and `sph-energy run FILE`",
            )],
        )
    })?;
    if let Some(path) = &a.write_case {
        sph_energy::output::atomic_write(path, case.to_toml().as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        note!("[sph-energy] wrote {}", path.display());
        if !a.run {
            return Ok(());
        }
    }
    runs::execute(&case, &a.out, None)?;
    Ok(())
}
