//! The backend of the `D`-dimensional scheme ([`crate::scheme::nd`]): RK4's stages as plain
//! element-wise loops over its own buffers, driven by the one [`super::step_on`].

use super::{Backend, StepInfo, StepRule, TimeStepControl, step_on};
use crate::motion::TankSample;
use crate::neighbours::NeighbourError;
use crate::particles::{RigState, State, Vector};
use crate::scheme::Powers;
use crate::scheme::nd::{SchemeNd, WorkspaceNd};

/// RK4's stage particles and the sums Σ w_s k_s (reused; no allocation once warmed up).
#[derive(Debug, Default)]
pub struct StagesNd<const D: usize> {
    pos: Vec<Vector<D>>,
    vel: Vec<Vector<D>>,
    rho: Vec<f64>,
    sum_u: Vec<Vector<D>>,
    sum_a: Vec<Vector<D>>,
    sum_drho: Vec<f64>,
    sum_de: Vec<f64>,
}

/// The CPU backend of [`SchemeNd`].
pub struct CpuNd<'a, const D: usize> {
    pub scheme: &'a SchemeNd<D>,
    pub ws: &'a mut WorkspaceNd<D>,
    pub stages: &'a mut StagesNd<D>,
}

impl<const D: usize> CpuNd<'_, D> {
    /// Σ += w k of the last evaluation, whose stage velocities are `stages.vel`.
    fn accumulate(&mut self, w: f64) {
        let s = &mut *self.stages;
        for (i, r) in self.ws.rates.iter().enumerate() {
            for a in 0..D {
                s.sum_u[i][a] += w * s.vel[i][a];
                s.sum_a[i][a] += w * r.acc[a];
            }
            s.sum_drho[i] += w * r.drho;
            s.sum_de[i] += w * r.de;
        }
    }
}

impl<const D: usize> Backend<D> for CpuNd<'_, D> {
    fn first_stage(
        &mut self,
        state: &State<D>,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError> {
        let n = state.len();
        let s = &mut *self.stages;
        s.vel.clone_from(&state.vel);
        s.pos.resize(n, [0.0; D]);
        s.rho.resize(n, 0.0);
        for v in [&mut s.sum_u, &mut s.sum_a] {
            v.clear();
            v.resize(n, [0.0; D]);
        }
        for v in [&mut s.sum_drho, &mut s.sum_de] {
            v.clear();
            v.resize(n, 0.0);
        }
        let st = state;
        self.scheme
            .rhs_rig(self.ws, st.t, st.rig, &st.pos, &st.vel, &st.rho, &st.mass)
    }

    fn next_stage(
        &mut self,
        state: &State<D>,
        cdt: f64,
        w_prev: f64,
        t: f64,
        rig: RigState,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError> {
        self.accumulate(w_prev);
        let s = &mut *self.stages;
        for (i, r) in self.ws.rates.iter().enumerate() {
            for a in 0..D {
                s.pos[i][a] = state.pos[i][a] + cdt * s.vel[i][a];
                s.vel[i][a] = state.vel[i][a] + cdt * r.acc[a];
            }
            s.rho[i] = state.rho[i] + cdt * r.drho;
        }
        self.scheme
            .rhs_rig(self.ws, t, rig, &s.pos, &s.vel, &s.rho, &state.mass)
    }

    fn combine(&mut self, state: &mut State<D>, h6: f64, w_last: f64) {
        self.accumulate(w_last);
        let s = &*self.stages;
        for i in 0..state.len() {
            for a in 0..D {
                state.pos[i][a] += h6 * s.sum_u[i][a];
                state.vel[i][a] += h6 * s.sum_a[i][a];
            }
            state.rho[i] += h6 * s.sum_drho[i];
            state.e[i] += h6 * s.sum_de[i];
        }
    }
}

/// The time-step rule's scales of `scheme` (a structure rides along with a tank on a rig).
pub fn rule_of<const D: usize>(scheme: &SchemeNd<D>) -> StepRule {
    StepRule {
        h: scheme.kernel.h,
        c0: scheme.physics.c0,
        nu: scheme.physics.nu(),
        rig: scheme.planar.as_ref().is_some_and(|t| t.rig().is_some()),
    }
}

/// The default time-step control of `scheme`, with δ-SPH's explicit limit C_δ h/(δ c0)
/// (docs/theory.md §4.3) and a moving tank's motion steps as its fixed limit.
pub fn control_of<const D: usize>(scheme: &SchemeNd<D>) -> TimeStepControl {
    let mut ctl = TimeStepControl::default();
    if scheme.delta > 0.0 {
        ctl.max_dt = super::COURANT_DELTA * scheme.kernel.h / (scheme.delta * scheme.physics.c0);
    }
    if let Some(m) = &scheme.motion {
        ctl.max_dt = ctl.max_dt.min(m.max_dt());
    }
    if let Some(t) = &scheme.planar {
        ctl.max_dt = ctl.max_dt.min(t.max_dt());
    }
    ctl
}

/// One RK4 step of `state` on the CPU (see [`super::Rk4::step`]).
pub fn step<const D: usize>(
    scheme: &SchemeNd<D>,
    ws: &mut WorkspaceNd<D>,
    stages: &mut StagesNd<D>,
    state: &mut State<D>,
    ctl: &TimeStepControl,
    dt_max: f64,
) -> Result<StepInfo, NeighbourError> {
    let mut cpu = CpuNd { scheme, ws, stages };
    step_on(&mut cpu, &rule_of(scheme), state, ctl, dt_max)
}
