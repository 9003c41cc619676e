//! The commands that run cases: a run, a resume, the standing wave, with the options shared by
//! all (SIMD form, interruption by SIGINT/SIGTERM, the end-of-run line).

use crate::args::{CheckpointArgs, OutArgs};
use crate::progress::CliProgress;
use anyhow::{Context, Result};
use sph_energy::case::Case;
use sph_energy::lanes::SimdForm;
use sph_energy::records::Summary;
use sph_energy::run::RunConfig;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// The instruction-set form of the vectorised passes: the widest the CPU has, or the baseline
/// when the environment variable `SPH_ENERGY_SIMD` is `sse2` (both give bitwise the same
/// results).
pub fn simd_form() -> SimdForm {
    match std::env::var("SPH_ENERGY_SIMD") {
        Ok(v) if v == "sse2" => SimdForm::Baseline,
        _ => SimdForm::Auto,
    }
}

/// Refuse a case whose run would not fit the machine's memory, before anything is built.
pub fn fits(case: &Case) -> Result<()> {
    sph_energy::resources::check_here(&case.size_phrase(), case.run_bytes())?;
    Ok(())
}

static KEEP_AWAKE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();

/// Set once at start-up: whether the pool's threads wait for work through a step.
pub fn set_keep_awake(on: bool) {
    let _ = KEEP_AWAKE.set(on);
}

/// Whether the pool's threads wait for work through a step (see `set_keep_awake`).
pub fn keep_awake() -> bool {
    *KEEP_AWAKE.get().unwrap_or(&true)
}

/// A flag raised by SIGINT or SIGTERM: the run stops at the end of the step with a checkpoint.
pub fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&flag))
            .context("installing the SIGINT/SIGTERM handler")?;
    }
    Ok(flag)
}

pub fn report_done(dir: &std::path::Path, summary: &Summary) {
    note!(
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
    if let Some(p) = &summary.packing {
        note!(
            "[sph-energy] packing: {} steps, {:.4} of settling in {:.1} s ({}), E_K/(M|g|D) = {:.2e}, largest displacement {:.3} Δx",
            p.steps,
            p.settling_time,
            p.wall_seconds,
            if p.converged {
                "converged"
            } else {
                "NOT converged: raise packing.max_time"
            },
            p.kinetic_ratio,
            p.max_displacement
        );
    }
    if let Some(l) = &summary.losses {
        let physical = match l.part("sub_grid") {
            Some(sgs) => format!("viscous and sub-grid, {sgs:.3e} of it"),
            None => "viscous".to_string(),
        };
        note!(
            "[sph-energy] energy lost: physical ({physical}) {:.3e}, numerical {:.3e} ({}): numerical share {:.3}",
            l.physical,
            l.numerical,
            l.numerical_words(),
            l.numerical_share
        );
    }
    for w in &summary.warnings {
        note!("[sph-energy] health warning: {w}");
    }
    say!("{}", dir.join("summary.json").display());
}

/// "1 thread", "4 threads": the pool this command runs on.
fn threads_phrase() -> String {
    match rayon::current_num_threads() {
        1 => "1 thread".into(),
        n => format!("{n} threads"),
    }
}

/// `--imbalance`, checked: a fraction above zero.
pub fn imbalance(f: Option<f64>) -> Result<Option<f64>> {
    match f {
        Some(x) if !(x.is_finite() && x > 0.0) => {
            anyhow::bail!("--imbalance {x}: must be a fraction above 0 (0.1: 10 % over the mean)")
        }
        f => Ok(f),
    }
}

pub fn execute(
    case: &Case,
    out: &OutArgs,
    comm: Option<&dyn sph_energy::comm::Comm>,
) -> Result<Summary> {
    let dir = out
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&case.name));
    note!(
        "[sph-energy] case {} → {} ({})",
        case.name,
        dir.display(),
        threads_phrase()
    );
    let mut obs = CliProgress::new();
    let cfg = RunConfig {
        snapshots: !out.no_snapshots,
        decomposition: !out.no_decomposition,
        checkpoint_every: out.ckpt.checkpoint_every,
        interrupt: Some(interrupt_flag()?),
        simd: simd_form(),
        keep_awake: keep_awake(),
        force: out.force,
        plain: out.ckpt.plain || comm.is_some(),
        imbalance: imbalance(out.ckpt.imbalance)?,
        ..RunConfig::new(dir.clone())
    };
    let result = sph_energy::run::run_on(case, &cfg, &mut obs, comm);
    if let Some(b) = &obs.bar {
        b.finish_and_clear();
    }
    let summary = result.with_context(|| format!("run {}", case.name))?;
    report_done(&dir, &summary);
    if out.plots {
        let files =
            sph_energy_plots::plot_run(&dir).with_context(|| format!("plot {}", dir.display()))?;
        note!(
            "[sph-energy] {} plots in {}",
            files.len(),
            dir.join("plots").display()
        );
    }
    Ok(summary)
}

pub fn resume_run(
    dir: &std::path::Path,
    ckpt: &CheckpointArgs,
    comm: Option<&dyn sph_energy::comm::Comm>,
) -> Result<Summary> {
    let (t, step, snapshots, decomposition) = sph_energy::run::checkpoint_options(dir)
        .with_context(|| format!("resume {}", dir.display()))?;
    let case = Case::from_file(&dir.join("case.toml"))
        .with_context(|| format!("resume {}", dir.display()))?;
    note!(
        "[sph-energy] resuming {} from step {step}, t = {} (of {}) ({})",
        dir.display(),
        sph_energy::text::num(t),
        sph_energy::text::num(case.time.t_end),
        threads_phrase()
    );
    let cfg = RunConfig {
        snapshots,
        decomposition,
        checkpoint_every: ckpt.checkpoint_every,
        interrupt: Some(interrupt_flag()?),
        simd: simd_form(),
        keep_awake: keep_awake(),
        plain: ckpt.plain || comm.is_some(),
        imbalance: imbalance(ckpt.imbalance)?,
        ..RunConfig::new(dir)
    };
    let mut obs = CliProgress::new();
    let result = sph_energy::run::resume_on(dir, &cfg, &mut obs, comm);
    if let Some(b) = &obs.bar {
        b.finish_and_clear();
    }
    let summary = result.with_context(|| format!("resume {}", dir.display()))?;
    report_done(dir, &summary);
    Ok(summary)
}
