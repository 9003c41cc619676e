//! One step of the decomposition as the integrator sees it: the [`Backend`] over a rank's own
//! particles, RK4's element-wise updates those of `integrator::nd` (`StagesNd`, written once).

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
        d.stages.start(state);
        d.exchange(
            self.index,
            &state.pos,
            &state.vel,
            &state.rho,
            &state.mass,
            true,
        );
        d.evaluate(self.index, state.t, state.rig)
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
        let (rates, slot) = (&d.ws.rates, &d.own_slot);
        d.stages.accumulate(w_prev, |i| rates[slot[i]]);
        d.stages.form(state, cdt, |i| rates[slot[i]]);
        let stages = std::mem::take(&mut d.stages);
        let (p, v, r) = stages.particles();
        d.exchange(self.index, p, v, r, &state.mass, false);
        d.stages = stages;
        d.evaluate(self.index, t, rig)
    }

    fn combine(&mut self, state: &mut State<D>, h6: f64, w_last: f64) {
        let d = &mut *self.dist;
        let (rates, slot) = (&d.ws.rates, &d.own_slot);
        d.stages.accumulate(w_last, |i| rates[slot[i]]);
        d.stages.combine(state, h6);
    }
}
