//! The CPU backend of the integrator: the stage particles, the stage sums and the rates of the
//! scheme's workspace, updated element-wise in chunks cut into runs per thread
//! (`parallel::for_each_balanced`), so that the results are bitwise independent of the thread
//! count.

use super::{Backend, evaluate};
use crate::motion::TankSample;
use crate::neighbours::NeighbourError;
use crate::parallel;
use crate::particles::{RigState, State, Vec2};
use crate::scheme::{ParticleRates, Powers, Scheme, Workspace};

/// The weighted sums of the RK4 stages' rates of one particle: Σ w_s (u_s, a_s, Dρ_s/Dt, ė_s).
#[derive(Debug, Clone, Copy, Default)]
struct StageSums {
    pos: Vec2,
    vel: Vec2,
    rho: f64,
    e: f64,
}

impl StageSums {
    #[inline]
    fn add(&mut self, w: f64, v: Vec2, r: &ParticleRates) {
        self.pos[0] += w * v[0];
        self.pos[1] += w * v[1];
        self.vel[0] += w * r.acc[0];
        self.vel[1] += w * r.acc[1];
        self.rho += w * r.drho;
        self.e += w * r.de;
    }
}

/// The stage particles and sums, reused from step to step.
#[derive(Debug, Default)]
pub(super) struct StageBuffers {
    pos: Vec<Vec2>,
    vel: Vec<Vec2>,
    rho: Vec<f64>,
    sums: Vec<StageSums>,
}

/// The CPU backend: the scheme's workspace (whose rates are the last evaluation's) and the stage
/// buffers.
pub struct Cpu<'a> {
    pub(super) ws: &'a mut Workspace,
    pub(super) stages: &'a mut StageBuffers,
}

impl Backend for Cpu<'_> {
    fn first_stage(
        &mut self,
        scheme: &Scheme,
        state: &State,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError> {
        let out = evaluate(
            scheme,
            self.ws,
            &state.pos,
            &state.vel,
            &state.rho,
            &state.mass,
            state.t,
            state.rig,
        )?;
        let n = state.len();
        let b = &mut *self.stages;
        b.sums.clear();
        b.sums.resize(n, StageSums::default());
        b.vel.clear();
        b.vel.extend_from_slice(&state.vel);
        b.pos.resize(n, [0.0; 2]);
        b.rho.resize(n, 0.0);
        Ok(out)
    }

    fn next_stage(
        &mut self,
        scheme: &Scheme,
        state: &State,
        cdt: f64,
        w_prev: f64,
        t: f64,
        rig: RigState,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError> {
        let n = state.len();
        let b = &mut *self.stages;
        let (ws_r, st) = (&*self.ws, state);
        let ch = parallel::chunk_len(n);
        let parts: Vec<_> = b
            .pos
            .chunks_mut(ch)
            .zip(b.vel.chunks_mut(ch))
            .zip(b.rho.chunks_mut(ch))
            .zip(b.sums.chunks_mut(ch))
            .enumerate()
            .collect();
        parallel::for_each_balanced(
            parts,
            |p| p.1.0.0.0.len(),
            |(b, (((sp, sv), sr), sums))| {
                for t in 0..sp.len() {
                    let i = b * ch + t;
                    let r = ws_r.rate(i);
                    let v_prev = sv[t];
                    sums[t].add(w_prev, v_prev, r);
                    sp[t] = [
                        st.pos[i][0] + cdt * v_prev[0],
                        st.pos[i][1] + cdt * v_prev[1],
                    ];
                    sv[t] = [st.vel[i][0] + cdt * r.acc[0], st.vel[i][1] + cdt * r.acc[1]];
                    sr[t] = st.rho[i] + cdt * r.drho;
                }
            },
        );
        evaluate(scheme, self.ws, &b.pos, &b.vel, &b.rho, &state.mass, t, rig)
    }

    fn combine(&mut self, state: &mut State, h6: f64, w_last: f64) {
        let n = state.len();
        let (ws, b) = (&*self.ws, &mut *self.stages);
        let sv = &b.vel;
        let ch = parallel::chunk_len(n);
        let parts: Vec<_> = state
            .pos
            .chunks_mut(ch)
            .zip(state.vel.chunks_mut(ch))
            .zip(state.rho.chunks_mut(ch))
            .zip(state.e.chunks_mut(ch))
            .zip(b.sums.chunks_mut(ch))
            .enumerate()
            .collect();
        parallel::for_each_balanced(
            parts,
            |p| p.1.1.len(),
            |(b, ((((pos, vel), rho), e), sums))| {
                for t in 0..pos.len() {
                    let i = b * ch + t;
                    let s = &mut sums[t];
                    s.add(w_last, sv[i], ws.rate(i));
                    pos[t][0] += h6 * s.pos[0];
                    pos[t][1] += h6 * s.pos[1];
                    vel[t][0] += h6 * s.vel[0];
                    vel[t][1] += h6 * s.vel[1];
                    rho[t] += h6 * s.rho;
                    e[t] += h6 * s.e;
                }
            },
        );
    }
}
