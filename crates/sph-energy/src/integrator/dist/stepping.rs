//! One step of the decomposition as the integrator sees it: the [`Backend`] over a rank's own
//! particles, RK4's element-wise updates as those of `integrator::nd`, in the same order.

use super::Dist;
use crate::integrator::Backend;
use crate::motion::TankSample;
use crate::neighbours::NeighbourError;
use crate::particles::{RigState, State};
use crate::scheme::Powers;

/// The backend of one step: the rank's state with the indices of its particles in the whole.
pub(super) struct Stepping<'a, 'c, const D: usize> {
    pub(super) dist: &'a mut Dist<'c, D>,
    pub(super) index: &'a [usize],
}

impl<const D: usize> Backend<D> for Stepping<'_, '_, D> {
    fn first_stage(
        &mut self,
        state: &State<D>,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError> {
        let d = &mut *self.dist;
        let n = state.len();
        d.s_vel.clone_from(&state.vel);
        d.s_pos.resize(n, [0.0; D]);
        d.s_rho.resize(n, 0.0);
        for v in [&mut d.sum_u, &mut d.sum_a] {
            v.clear();
            v.resize(n, [0.0; D]);
        }
        for v in [&mut d.sum_drho, &mut d.sum_de] {
            v.clear();
            v.resize(n, 0.0);
        }
        d.exchange(
            self.index,
            &state.pos,
            &state.vel,
            &state.rho,
            &state.mass,
            true,
        );
        Ok((d.evaluate(self.index, state.t, state.rig)?, None))
    }

    fn next_stage(
        &mut self,
        state: &State<D>,
        cdt: f64,
        w_prev: f64,
        t: f64,
        rig: RigState,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError> {
        let d = &mut *self.dist;
        d.accumulate(w_prev);
        for i in 0..state.len() {
            let r = &d.ws.rates[d.own_slot[i]];
            for a in 0..D {
                d.s_pos[i][a] = state.pos[i][a] + cdt * d.s_vel[i][a];
                d.s_vel[i][a] = state.vel[i][a] + cdt * r.acc[a];
            }
            d.s_rho[i] = state.rho[i] + cdt * r.drho;
        }
        let (p, v, r) = (
            std::mem::take(&mut d.s_pos),
            std::mem::take(&mut d.s_vel),
            std::mem::take(&mut d.s_rho),
        );
        d.exchange(self.index, &p, &v, &r, &state.mass, false);
        (d.s_pos, d.s_vel, d.s_rho) = (p, v, r);
        Ok((d.evaluate(self.index, t, rig)?, None))
    }

    fn combine(&mut self, state: &mut State<D>, h6: f64, w_last: f64) {
        let d = &mut *self.dist;
        d.accumulate(w_last);
        for i in 0..state.len() {
            for a in 0..D {
                state.pos[i][a] += h6 * d.sum_u[i][a];
                state.vel[i][a] += h6 * d.sum_a[i][a];
            }
            state.rho[i] += h6 * d.sum_drho[i];
            state.e[i] += h6 * d.sum_de[i];
        }
    }
}
