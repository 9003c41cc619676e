//! `sph-energy sweep`: the paper's matrix of standing-wave runs.

use crate::args::SweepArgs;
use crate::progress::CliProgress;
use crate::runs::{interrupt_flag, keep_awake, simd_form};
use anyhow::{Context, Result, bail};
use sph_energy::run::RunConfig;
use std::path::PathBuf;
use std::time::Instant;

pub fn sweep(a: SweepArgs) -> Result<()> {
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
        say!("index\tRe\teps\tresolution\tt_end [T_lin]\tt_end [√(H/g)]\tstate\tdir");
        for s in &specs {
            let t_lin = s.case.standing_wave.as_ref().map_or(1.0, |m| m.t_lin);
            say!(
                "{}\t{}\t{}\t{}\t{:.4}\t{:.4}\t{:?}\t{}",
                s.index,
                s.re,
                s.eps,
                matrix.resolution,
                s.case.time.t_end / t_lin,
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
        keep_awake: keep_awake(),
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
            note!("[sph-energy] {tag}: completed, skipped");
            continue;
        }
        note!("[sph-energy] {tag}: running → {}", s.dir.display());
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
            note!(
                "[sph-energy] {tag}: done in {:.1} s, max |residual| {:.2e}; sweep {:.0} % of the work, elapsed {:.0} s, ETA {:.0} s",
                sm.wall_seconds,
                sm.max_abs_residual,
                100.0 * done / total.max(1e-300),
                elapsed,
                eta
            );
        }
    }
    say!("{}", root.display());
    Ok(())
}
