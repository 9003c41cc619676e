//! `sph-energy bench --case CASE.toml` of a 3D case: the 3D scheme's throughput on the case
//! users write (one warm-up step, then the timed steps), on the pool the command runs on, and
//! the same steps on one thread, which must give the same bits.

use super::BenchError;
use crate::case::three_d::Case3d;
use crate::integrator::nd as ind;
use crate::scheme::nd::WorkspaceNd;
use serde::Serialize;
use std::time::Instant;

/// What the 3D bench measured.
#[derive(Debug, Clone, Serialize)]
pub struct Bench3dReport {
    pub case: String,
    pub particles: usize,
    pub wall_particles: usize,
    pub steps: usize,
    pub threads: usize,
    pub wall_seconds: f64,
    /// Ordered (particle, neighbour) pairs inside the support over the timed evaluations.
    pub pair_interactions_per_second: f64,
    pub particle_steps_per_second: f64,
    /// The same steps on one thread: its wall time, and whether its state is the pool's, bit
    /// for bit.
    pub one_thread_wall_seconds: f64,
    pub one_thread_bitwise_equal: bool,
    pub peak_rss_bytes: Option<u64>,
    pub state_digest: String,
}

/// Time `steps` RK4 steps of `case` (after one warm-up step).
pub fn bench_3d(case: &Case3d, steps: usize) -> Result<Bench3dReport, BenchError> {
    if steps == 0 {
        return Err(BenchError::Input("--steps must be at least 1".into()));
    }
    let setup = case.build()?;
    let scheme = setup.scheme;
    let ctl = ind::control_of(&scheme);
    let run = || -> Result<(f64, u64, crate::particles::State<3>), BenchError> {
        let (mut ws, mut st) = (WorkspaceNd::default(), ind::StagesNd::default());
        let mut state = setup.state.clone();
        ind::step(&scheme, &mut ws, &mut st, &mut state, &ctl, f64::INFINITY)?;
        let (clock, mut pairs) = (Instant::now(), 0u64);
        for _ in 0..steps {
            pairs += ind::step(&scheme, &mut ws, &mut st, &mut state, &ctl, f64::INFINITY)?.pairs;
        }
        Ok((clock.elapsed().as_secs_f64(), pairs, state))
    };
    let (wall, pairs, state) = run()?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let (one, _, one_state) = pool.install(run)?;
    let n = state.len();
    Ok(Bench3dReport {
        case: case.name.clone(),
        particles: n,
        wall_particles: scheme.walls.as_ref().map_or(0, |w| w.len()),
        steps,
        threads: rayon::current_num_threads(),
        wall_seconds: wall,
        pair_interactions_per_second: pairs as f64 / wall,
        particle_steps_per_second: (n * steps) as f64 / wall,
        one_thread_wall_seconds: one,
        one_thread_bitwise_equal: one_state == state,
        peak_rss_bytes: super::peak_rss_bytes(),
        state_digest: state.digest(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bench of a small 3D case counts its pairs and gives the same bits on one thread as
    /// on the pool.
    #[test]
    fn a_3d_bench_is_bitwise_the_same_on_one_thread() {
        let case = crate::apps::spheric2::Spheric2 {
            per_column: 4,
            ..Default::default()
        }
        .case();
        let r = bench_3d(&case, 2).unwrap();
        assert!(r.pair_interactions_per_second > 0.0 && r.particles > 0);
        assert!(r.one_thread_bitwise_equal);
        assert!(bench_3d(&case, 0).is_err());
    }
}
