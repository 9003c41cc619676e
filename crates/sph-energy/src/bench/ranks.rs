//! `sph-energy bench --mpi --case CASE.toml` (under `mpirun -np N`, or alone): the domain
//! decomposition's steps of a 3D case on every rank of the job, timed, with the halo's share of a
//! step (the collective calls' time over the stepping time), and on rank 0 the same steps on one
//! process, for the strong scaling and the check that the ranks gave its bits.

use super::BenchError;
use crate::case::three_d::Case3d;
use crate::comm::Comm;
use crate::integrator::dist::Dist;
use crate::integrator::nd as ind;
use crate::scheme::nd::WorkspaceNd;
use serde::Serialize;
use std::time::Instant;

/// What the decomposition's bench measured (rank 0's view).
#[derive(Debug, Clone, Serialize)]
pub struct RanksReport {
    pub case: String,
    pub particles: usize,
    pub ranks: usize,
    pub threads_per_rank: usize,
    pub steps: usize,
    /// The timed steps over the ranks (after one warm-up step).
    pub wall_seconds: f64,
    /// Rank 0's seconds in collective calls (halo exchange, reductions, migration) over them,
    /// and their share of its stepping time.
    pub comm_seconds: f64,
    pub halo_share: f64,
    /// Rank 0's own and halo particles at the last step.
    pub own_particles: usize,
    pub halo_particles: usize,
    /// Particle-steps per second per rank (the weak-scaling figure: equal for an ideal code at
    /// equal particles per rank).
    pub particle_steps_per_second_per_rank: f64,
    /// The same steps on one process (rank 0 alone, its threads), its time, and whether the
    /// ranks' state is its state bit for bit.
    pub one_process_wall_seconds: f64,
    pub bitwise_equal: bool,
    /// T₁ / (N T_N).
    pub strong_efficiency: f64,
}

/// Time `steps` steps of `case` over the ranks of `comm` (every rank calls it), then on rank 0
/// alone; the report on rank 0, `None` on the others.
pub fn bench_ranks(
    case: &Case3d,
    steps: usize,
    comm: &dyn Comm,
) -> Result<Option<RanksReport>, BenchError> {
    if steps == 0 {
        return Err(BenchError::Input("--steps must be at least 1".into()));
    }
    let setup = case.build()?;
    let scheme = setup.scheme;
    let ctl = ind::control_of(&scheme);
    let (mut dist, mut local) = Dist::new(scheme.clone(), comm, &setup.state);
    dist.step(&mut local, &ctl, f64::INFINITY)?;
    let (c0, clock) = (dist.comm_seconds(), Instant::now());
    for _ in 0..steps {
        dist.step(&mut local, &ctl, f64::INFINITY)?;
    }
    let wall = clock.elapsed().as_secs_f64();
    let comm_seconds = dist.comm_seconds() - c0;
    let (own, halo) = (dist.report.own_particles, dist.report.halo_particles);
    let mut whole = setup.state.clone();
    let root = comm.rank() == 0;
    dist.gather(&local, root.then_some(&mut whole));
    if !root {
        return Ok(None);
    }
    let (mut ws, mut st) = (WorkspaceNd::default(), ind::StagesNd::default());
    let mut one = setup.state.clone();
    ind::step(&scheme, &mut ws, &mut st, &mut one, &ctl, f64::INFINITY)?;
    let clock = Instant::now();
    for _ in 0..steps {
        ind::step(&scheme, &mut ws, &mut st, &mut one, &ctl, f64::INFINITY)?;
    }
    let one_wall = clock.elapsed().as_secs_f64();
    let n = one.len();
    let ranks = comm.size();
    Ok(Some(RanksReport {
        case: case.name.clone(),
        particles: n,
        ranks,
        threads_per_rank: rayon::current_num_threads(),
        steps,
        wall_seconds: wall,
        comm_seconds,
        halo_share: comm_seconds / wall,
        own_particles: own,
        halo_particles: halo,
        particle_steps_per_second_per_rank: (n * steps) as f64 / wall / ranks as f64,
        one_process_wall_seconds: one_wall,
        bitwise_equal: one == whole,
        strong_efficiency: one_wall / (ranks as f64 * wall),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::comm::Threads;

    /// On 2 thread ranks the bench's steps are one process's, bit for bit, with a halo.
    #[test]
    fn the_ranks_bench_gives_one_process_s_bits() {
        let case = crate::apps::spheric2::Spheric2 {
            per_column: 4,
            ..Default::default()
        }
        .case();
        let got: Vec<_> = std::thread::scope(|s| {
            let hs: Vec<_> = Threads::ranks(2)
                .into_iter()
                .map(|c| {
                    let case = &case;
                    s.spawn(move || bench_ranks(case, 3, &c).unwrap())
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let r = got.into_iter().flatten().next().unwrap();
        assert!(r.bitwise_equal && r.ranks == 2 && r.halo_particles > 0);
        assert!(r.halo_share > 0.0 && r.halo_share < 1.0);
    }
}
