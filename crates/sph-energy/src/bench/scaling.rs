//! The parallel efficiency measured in one process: rounds of the same steps from the same
//! state on one thread and on all the pool's threads (alternating which goes first, so that the
//! machine's drift over minutes cancels in each round's ratio), each beside two references of
//! what the machine itself gives that many threads in those seconds: private register
//! arithmetic, and the same one-thread steps run at once on every thread, each on its own copy
//! of the state and workspace (the workload's capacity: caches, memory bandwidth, clock and the
//! hypervisor included). The states are checked bitwise equal.

use super::{BenchError, Workload};
use crate::integrator::Rk4;
use crate::particles::State;
use crate::scheme::Workspace;
use serde::Serialize;
use std::time::Instant;

/// The efficiencies of the rounds and their spread (efficiency = rate on N threads / (N × rate on
/// one)).
#[derive(Debug, Clone, Serialize)]
pub struct ScalingReport {
    pub rounds: usize,
    pub threads: usize,
    pub efficiency_median: f64,
    pub efficiency_min: f64,
    pub efficiency_max: f64,
    pub efficiency_of_totals: f64,
    pub efficiencies: Vec<f64>,
    pub one_thread_wall_seconds: Vec<f64>,
    pub threads_wall_seconds: Vec<f64>,
    pub machine_efficiency_median: f64,
    pub machine_efficiency_min: f64,
    pub machine_efficiency_max: f64,
    pub machine_efficiencies: Vec<f64>,
    pub relative_efficiency_median: f64,
    pub relative_efficiency_min: f64,
    pub relative_efficiency_max: f64,
    pub co_run_wall_seconds: Vec<f64>,
    pub workload_efficiencies: Vec<f64>,
    pub workload_efficiency_median: f64,
    pub workload_efficiency_min: f64,
    pub workload_efficiency_max: f64,
    pub efficiency_relative_to_workload_median: f64,
    pub efficiency_relative_to_workload_min: f64,
    pub efficiency_relative_to_workload_max: f64,
    pub bitwise_equal: bool,
}

/// Private floating-point work for the machine reference: four independent chains of a square
/// root and a division per iteration (the pair pass's limiting operations), on registers only.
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

/// `rounds` rounds of the steps of `w` (`end` the state they reach, `wall` the timed run's wall
/// time on the pool).
pub(super) fn measure(
    w: &mut Workload,
    end: &State,
    wall: f64,
    steps: usize,
    rounds: usize,
) -> Result<ScalingReport, BenchError> {
    let threads = rayon::current_num_threads();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    // the machine reference: about a quarter of the one-thread steps (≈ threads × the timed
    // run's wall time), at least 20 ms
    let unit = {
        let start = Instant::now();
        std::hint::black_box(machine_reference_work(1.0, 100_000));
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
    // the workload's reference: one one-thread pool, state and workspace per thread, warmed by
    // one step; its wall time is that of the last to finish
    let pools: Vec<rayon::ThreadPool> = (0..threads)
        .map(|_| rayon::ThreadPoolBuilder::new().num_threads(1).build())
        .collect::<Result<_, _>>()?;
    let scheme = w.setup.scheme.clone();
    let control = w.setup.control;
    let keep_awake = w.rk.keep_awake;
    let mut copies: Vec<(Workspace, Rk4)> = Vec::with_capacity(threads);
    for p in &pools {
        let (mut ws, mut rk, mut s) = (Workspace::default(), Rk4::new(keep_awake), w.start.clone());
        p.install(|| rk.step(&scheme, &mut ws, &mut s, &control, f64::INFINITY))?;
        copies.push((ws, rk));
    }
    let start_state = w.start.clone();
    let co_run = |copies: &mut Vec<(Workspace, Rk4)>| -> Result<(f64, bool), BenchError> {
        let go = std::sync::Barrier::new(threads);
        let walls: Vec<Result<(f64, bool), BenchError>> = std::thread::scope(|sc| {
            let handles: Vec<_> = copies
                .iter_mut()
                .zip(&pools)
                .map(|((ws, rk), p)| {
                    let (go, scheme, start_state) = (&go, &scheme, &start_state);
                    sc.spawn(move || {
                        p.install(|| -> Result<(f64, bool), BenchError> {
                            let mut s = start_state.clone();
                            go.wait();
                            let t0 = Instant::now();
                            for _ in 0..steps {
                                rk.step(scheme, ws, &mut s, &control, f64::INFINITY)?;
                            }
                            Ok((t0.elapsed().as_secs_f64(), s == *end))
                        })
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or(Err(BenchError::Panicked)))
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
        let mut timed = |which: usize| -> Result<f64, BenchError> {
            let (t, s) = match which {
                0 => {
                    let (t, _, s, _) = one.install(|| w.measure(&scheme, steps))?;
                    (t, s == *end)
                }
                1 => {
                    let (t, _, s, _) = w.measure(&scheme, steps)?;
                    (t, s == *end)
                }
                _ => co_run(&mut copies)?,
            };
            identical &= s;
            Ok(t)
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
        let wl = t1 / tco;
        effs.push(e);
        machine.push(m);
        relative.push(e / m);
        workload.push(wl);
        to_workload.push(e / wl);
        t1s.push(t1);
        tns.push(tn);
        tcos.push(tco);
    }
    if !identical {
        return Err(BenchError::NotBitwise(threads));
    }
    let (s1, sn): (f64, f64) = (t1s.iter().sum(), tns.iter().sum());
    let (lo, med, hi) = spread(&effs);
    let (mlo, mmed, mhi) = spread(&machine);
    let (rlo, rmed, rhi) = spread(&relative);
    let (wlo, wmed, whi) = spread(&workload);
    let (xlo, xmed, xhi) = spread(&to_workload);
    Ok(ScalingReport {
        rounds,
        threads,
        efficiency_median: med,
        efficiency_min: lo,
        efficiency_max: hi,
        efficiency_of_totals: s1 / (threads as f64 * sn),
        efficiencies: effs,
        one_thread_wall_seconds: t1s,
        threads_wall_seconds: tns,
        machine_efficiency_median: mmed,
        machine_efficiency_min: mlo,
        machine_efficiency_max: mhi,
        machine_efficiencies: machine,
        relative_efficiency_median: rmed,
        relative_efficiency_min: rlo,
        relative_efficiency_max: rhi,
        co_run_wall_seconds: tcos,
        workload_efficiencies: workload,
        workload_efficiency_median: wmed,
        workload_efficiency_min: wlo,
        workload_efficiency_max: whi,
        efficiency_relative_to_workload_median: xmed,
        efficiency_relative_to_workload_min: xlo,
        efficiency_relative_to_workload_max: xhi,
        bitwise_equal: identical,
    })
}
