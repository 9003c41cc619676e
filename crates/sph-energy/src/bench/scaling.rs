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

/// The machine's own capacity: the same private register work on one thread and on all.
struct MachineReference {
    one: rayon::ThreadPool,
    threads: usize,
    /// Iterations per thread: about a quarter of the one-thread steps (≈ threads × the timed
    /// run's wall time), at least 20 ms.
    unit: usize,
}

impl MachineReference {
    fn new(threads: usize, wall: f64) -> Result<Self, BenchError> {
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
        let start = Instant::now();
        std::hint::black_box(machine_reference_work(1.0, 100_000));
        let per = start.elapsed().as_secs_f64() / 100_000.0;
        let one_thread_steps = threads as f64 * wall;
        let unit = ((0.25 * one_thread_steps).max(0.02) / (threads as f64 * per)).ceil() as usize;
        Ok(Self { one, threads, unit })
    }

    /// Wall time of `threads` units of work on one thread (`on_one`) or one unit per thread.
    fn time(&self, on_one: bool) -> f64 {
        let start = Instant::now();
        if on_one {
            self.one.install(|| {
                for t in 0..self.threads {
                    std::hint::black_box(machine_reference_work(t as f64, self.unit));
                }
            });
        } else {
            rayon::broadcast(|ctx| {
                std::hint::black_box(machine_reference_work(ctx.index() as f64, self.unit));
            });
        }
        start.elapsed().as_secs_f64()
    }
}

/// The workload's reference: one one-thread pool, state and workspace per thread, warmed by one
/// step; the same steps run on all at once.
struct CoRun {
    pools: Vec<rayon::ThreadPool>,
    copies: Vec<(Workspace, Rk4)>,
}

impl CoRun {
    fn new(w: &Workload, threads: usize) -> Result<Self, BenchError> {
        let pools: Vec<rayon::ThreadPool> = (0..threads)
            .map(|_| rayon::ThreadPoolBuilder::new().num_threads(1).build())
            .collect::<Result<_, _>>()?;
        let (scheme, control) = (&w.setup.scheme, &w.setup.control);
        let mut copies = Vec::with_capacity(threads);
        for p in &pools {
            let (mut ws, mut rk, mut s) = (
                Workspace::default(),
                Rk4::new(w.rk.keep_awake),
                w.start.clone(),
            );
            p.install(|| rk.step(scheme, &mut ws, &mut s, control, f64::INFINITY))?;
            copies.push((ws, rk));
        }
        Ok(Self { pools, copies })
    }

    /// The wall time of the last copy to finish `steps` steps, and whether every copy reached
    /// `end` bitwise.
    fn run(&mut self, w: &Workload, steps: usize, end: &State) -> Result<(f64, bool), BenchError> {
        let go = std::sync::Barrier::new(self.pools.len());
        let (scheme, control, start_state) = (&w.setup.scheme, &w.setup.control, &w.start);
        let walls: Vec<Result<(f64, bool), BenchError>> = std::thread::scope(|sc| {
            let handles: Vec<_> = self
                .copies
                .iter_mut()
                .zip(&self.pools)
                .map(|((ws, rk), p)| {
                    let go = &go;
                    sc.spawn(move || {
                        p.install(|| -> Result<(f64, bool), BenchError> {
                            let mut s = start_state.clone();
                            go.wait();
                            let t0 = Instant::now();
                            for _ in 0..steps {
                                rk.step(scheme, ws, &mut s, control, f64::INFINITY)?;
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
    }
}

/// One round's wall times: one thread, all threads, the co-run, and the machine reference on one
/// thread and on all.
struct Round {
    t1: f64,
    tn: f64,
    tco: f64,
    r1: f64,
    rn: f64,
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
    let machine = MachineReference::new(threads, wall)?;
    let mut co = CoRun::new(w, threads)?;
    let scheme = w.setup.scheme.clone();
    let mut identical = true;
    let mut timed_rounds = Vec::with_capacity(rounds);
    for round in 0..rounds {
        let mut timed = |which: usize| -> Result<f64, BenchError> {
            let (t, s) = match which {
                0 => {
                    let (t, _, s, _) = machine.one.install(|| w.measure(&scheme, steps))?;
                    (t, s == *end)
                }
                1 => {
                    let (t, _, s, _) = w.measure(&scheme, steps)?;
                    (t, s == *end)
                }
                _ => co.run(w, steps, end)?,
            };
            identical &= s;
            Ok(t)
        };
        // one thread, all threads, the co-run (or the reverse), between the references
        let r = if round % 2 == 0 {
            let r1 = machine.time(true);
            let (t1, tn, tco) = (timed(0)?, timed(1)?, timed(2)?);
            [t1, tn, tco, r1, machine.time(false)]
        } else {
            let rn = machine.time(false);
            let (tco, tn, t1) = (timed(2)?, timed(1)?, timed(0)?);
            [t1, tn, tco, machine.time(true), rn]
        };
        let [t1, tn, tco, r1, rn] = r;
        timed_rounds.push(Round {
            t1,
            tn,
            tco,
            r1,
            rn,
        });
    }
    if !identical {
        return Err(BenchError::NotBitwise(threads));
    }
    Ok(report(&timed_rounds, threads))
}

/// The efficiencies of the rounds and their spreads.
fn report(rounds: &[Round], threads: usize) -> ScalingReport {
    let n = threads as f64;
    let effs: Vec<f64> = rounds.iter().map(|r| r.t1 / (n * r.tn)).collect();
    let machine: Vec<f64> = rounds.iter().map(|r| r.r1 / (n * r.rn)).collect();
    let relative: Vec<f64> = effs.iter().zip(&machine).map(|(e, m)| e / m).collect();
    // the co-run does `threads` times the one-thread work on `threads` threads
    let workload: Vec<f64> = rounds.iter().map(|r| r.t1 / r.tco).collect();
    let to_workload: Vec<f64> = effs.iter().zip(&workload).map(|(e, w)| e / w).collect();
    let t1s: Vec<f64> = rounds.iter().map(|r| r.t1).collect();
    let tns: Vec<f64> = rounds.iter().map(|r| r.tn).collect();
    let (s1, sn): (f64, f64) = (t1s.iter().sum(), tns.iter().sum());
    let (lo, med, hi) = spread(&effs);
    let (mlo, mmed, mhi) = spread(&machine);
    let (rlo, rmed, rhi) = spread(&relative);
    let (wlo, wmed, whi) = spread(&workload);
    let (xlo, xmed, xhi) = spread(&to_workload);
    ScalingReport {
        rounds: rounds.len(),
        threads,
        efficiency_median: med,
        efficiency_min: lo,
        efficiency_max: hi,
        efficiency_of_totals: s1 / (n * sn),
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
        co_run_wall_seconds: rounds.iter().map(|r| r.tco).collect(),
        workload_efficiencies: workload,
        workload_efficiency_median: wmed,
        workload_efficiency_min: wlo,
        workload_efficiency_max: whi,
        efficiency_relative_to_workload_median: xmed,
        efficiency_relative_to_workload_min: xlo,
        efficiency_relative_to_workload_max: xhi,
        bitwise_equal: true,
    }
}
