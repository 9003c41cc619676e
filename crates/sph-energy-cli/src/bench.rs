//! `sph-energy bench`: the library's benchmark harness, printed as text or JSON.

use crate::args::BenchArgs;
use crate::runs::{keep_awake, simd_form};
use anyhow::Result;
use sph_energy::bench::{BenchConfig, run_bench};

pub fn bench(a: BenchArgs) -> Result<()> {
    if a.mpi {
        return bench_ranks(&a, &sph_energy::comm::Solo);
    }
    if let Some(path) = &a.case {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("reading {}: {e}", path.display()))?;
        if sph_energy::case::three_d::is_3d(&text) {
            return bench_3d(&a, path);
        }
    }
    let case = match &a.case {
        Some(path) => Some(sph_energy::case::Case::from_file(path)?),
        None => None,
    };
    let r = run_bench(&BenchConfig {
        resolution: a.resolution,
        case,
        steps: a.steps,
        determinism: a.determinism,
        diagnostics: a.diagnostics,
        scaling: a.scaling,
        walls: a.walls,
        simd: simd_form(),
        keep_awake: keep_awake(),
    })?;
    if a.json {
        say!("{}", serde_json::to_string(&r)?);
        return Ok(());
    }
    say!(
        "particles {} (+{} ghosts), mean neighbours {:.1}, RHS evaluations {}, wall {:.3} s, {:.3e} pair interactions/s, {:.3e} particle-steps/s, {} threads, {} build, {} pair pass",
        r.particles,
        r.ghosts,
        r.mean_neighbours,
        r.rhs_evaluations,
        r.wall_seconds,
        r.pair_interactions_per_second,
        r.particle_steps_per_second,
        r.threads,
        r.profile,
        r.simd
    );
    let p = &r.passes;
    say!(
        "passes (share of the timed wall time): neighbour build {:.1} %, walls {:.1} %, δ-SPH {:.1} %, fluid pairs {:.1} %, ghost pairs and rates {:.1} %, tank frame {:.1} %, the rest of the step {:.1} %",
        100.0 * p.neighbours_share,
        100.0 * p.walls_share,
        100.0 * p.delta_share,
        100.0 * p.pairs_share,
        100.0 * p.rates_share,
        100.0 * p.frame_share,
        100.0 * p.other_share
    );
    if let Some(b) = r.peak_rss_bytes {
        say!(
            "peak resident memory {:.1} MB ({:.0} bytes per particle, the whole process: state, RK4 stages, neighbour lists, ghosts)",
            b as f64 / 1e6,
            b as f64 / r.particles as f64
        );
    }
    if let Some(d) = &r.diagnostics {
        say!(
            "diagnostics: {:.2} ms per evaluation (median of {}) = {:.2} RHS evaluations; one per energy row of {:.4} s = {} steps: +{:.1} % wall time",
            1e3 * d.median_seconds_per_evaluation,
            d.evaluations,
            d.rhs_evaluations_equivalent,
            d.energy_interval,
            d.steps_per_energy_row,
            100.0 * d.added_wall_time_fraction
        );
    }
    if let Some(w) = &r.walls {
        say!(
            "walls (dam break, {} particles, {} wall particles, best of 2 × {} steps): {:.2} ms/step without walls, {:.2} mirrored ghosts ({:.1} % of a step), {:.2} dummy particles ({:.1} %, {:.2}× the ghosts), {:.2} dummy + δ-SPH (δ-SPH {:.1} % of a step), {:.2} dummy + δ-LES-SPH ({:.3}× δ-SPH)",
            w.dam_break_particles,
            w.wall_particles,
            w.steps,
            1e3 * w.seconds_per_step_no_walls,
            1e3 * w.seconds_per_step_mirror,
            100.0 * w.mirror_share_of_step,
            1e3 * w.seconds_per_step_dummy,
            100.0 * w.dummy_share_of_step,
            w.dummy_over_mirror,
            1e3 * w.seconds_per_step_dummy_delta,
            100.0 * w.delta_share_of_step,
            1e3 * w.seconds_per_step_dummy_les,
            w.les_over_delta
        );
    }
    if let Some(d) = &r.scaling {
        say_scaling(d, r.steps);
    }
    if let Some(d) = &r.determinism {
        say!(
            "determinism: ordered reduction {:.3} s, unordered {:.3} s for the same steps: throughput ratio ordered/unordered = {:.4}; unordered result bitwise equal: {}",
            d.ordered_wall_seconds,
            d.unordered_wall_seconds,
            d.throughput_ratio_ordered_over_unordered,
            d.unordered_result_bitwise_equal
        );
    }
    Ok(())
}

/// The parallel efficiency's three lines (`--scaling`).
fn say_scaling(d: &sph_energy::bench::ScalingReport, steps: usize) {
    say!(
        "scaling: parallel efficiency on {} threads, {} rounds of the same {} steps on 1 and {} threads: median {:.1} % (range {:.1}–{:.1} %, of the summed times {:.1} %); states bitwise equal: {}",
        d.threads,
        d.rounds,
        steps,
        d.threads,
        100.0 * d.efficiency_median,
        100.0 * d.efficiency_min,
        100.0 * d.efficiency_max,
        100.0 * d.efficiency_of_totals,
        d.bitwise_equal
    );
    say!(
        "scaling: the machine's own efficiency in the same rounds (private floating-point work per thread): median {:.1} % (range {:.1}–{:.1} %); the steps' efficiency relative to it: median {:.1} % (range {:.1}–{:.1} %)",
        100.0 * d.machine_efficiency_median,
        100.0 * d.machine_efficiency_min,
        100.0 * d.machine_efficiency_max,
        100.0 * d.relative_efficiency_median,
        100.0 * d.relative_efficiency_min,
        100.0 * d.relative_efficiency_max,
    );
    say!(
        "scaling: the same one-thread steps run at once on every thread, each on its own copy (the machine's capacity for this work): efficiency median {:.1} % (range {:.1}–{:.1} %); the steps' efficiency relative to it: median {:.1} % (range {:.1}–{:.1} %)",
        100.0 * d.workload_efficiency_median,
        100.0 * d.workload_efficiency_min,
        100.0 * d.workload_efficiency_max,
        100.0 * d.efficiency_relative_to_workload_median,
        100.0 * d.efficiency_relative_to_workload_min,
        100.0 * d.efficiency_relative_to_workload_max,
    );
}

/// `bench --case` of a 3D case file: the 3D scheme's steps, on the pool and on one thread.
fn bench_3d(a: &BenchArgs, path: &std::path::Path) -> Result<()> {
    if a.determinism || a.diagnostics || a.scaling.is_some() || a.walls {
        anyhow::bail!(
            "--determinism, --diagnostics, --scaling and --walls are the 2D bench's; a 3D case \
             reports its throughput and compares one thread's bits with the pool's"
        );
    }
    let case = sph_energy::case::three_d::Case3d::from_file(path)?;
    let r = sph_energy::bench::three_d::bench_3d(&case, a.steps)?;
    if a.json {
        say!("{}", serde_json::to_string(&r)?);
        return Ok(());
    }
    say!(
        "3D case {}: {} particles (+{} wall particles), {} steps on {} threads in {:.3} s: {:.3e} pair interactions/s, {:.3e} particle-steps/s; on one thread {:.3} s ({:.2}x), bitwise the same: {}",
        r.case,
        r.particles,
        r.wall_particles,
        r.steps,
        r.threads,
        r.wall_seconds,
        r.pair_interactions_per_second,
        r.particle_steps_per_second,
        r.one_thread_wall_seconds,
        r.one_thread_wall_seconds / r.wall_seconds,
        r.one_thread_bitwise_equal
    );
    if let Some(b) = r.peak_rss_bytes {
        say!(
            "peak resident memory {:.1} MB ({:.0} bytes per fluid particle, walls included)",
            b as f64 / 1e6,
            b as f64 / r.particles as f64
        );
    }
    Ok(())
}

/// `bench --mpi`: the decomposition's steps of a 3D case over the ranks of `comm` (every rank
/// calls it; rank 0 prints).
pub fn bench_ranks(a: &BenchArgs, comm: &dyn sph_energy::comm::Comm) -> Result<()> {
    let path = a.case.as_ref().expect("clap requires --case with --mpi");
    let case = sph_energy::case::three_d::Case3d::from_file(path)?;
    let Some(r) = sph_energy::bench::ranks::bench_ranks(&case, a.steps, comm)? else {
        return Ok(());
    };
    if a.json {
        say!("{}", serde_json::to_string(&r)?);
        return Ok(());
    }
    say!(
        "3D case {} on {} ranks x {} threads: {} particles, {} steps in {:.3} s ({:.3e} \
         particle-steps/s per rank); halo {:.1} % of a step (rank 0: {} own, {} halo particles); \
         one process {:.3} s: strong-scaling efficiency {:.1} %; bitwise the same: {}",
        r.case,
        r.ranks,
        r.threads_per_rank,
        r.particles,
        r.steps,
        r.wall_seconds,
        r.particle_steps_per_second_per_rank,
        100.0 * r.halo_share,
        r.own_particles,
        r.halo_particles,
        r.one_process_wall_seconds,
        100.0 * r.strong_efficiency,
        r.bitwise_equal
    );
    Ok(())
}
