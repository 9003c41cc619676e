//! The backend of the `D`-dimensional scheme ([`crate::scheme::nd`]): RK4's stages as plain
//! element-wise loops over its own buffers, driven by the one [`super::step_on`].

use super::{Backend, StepInfo, StepRule, TimeStepControl, step_on};
use crate::motion::TankSample;
use crate::neighbours::NeighbourError;
use crate::particles::{RigState, State, Vector};
use crate::scheme::Powers;
use crate::scheme::nd::{RatesNd, SchemeNd, WorkspaceNd};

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

impl<const D: usize> StagesNd<D> {
    /// The step's start: the stage velocities at `state`, the sums zeroed.
    pub(crate) fn start(&mut self, state: &State<D>) {
        let n = state.len();
        self.vel.clone_from(&state.vel);
        self.pos.resize(n, [0.0; D]);
        self.rho.resize(n, 0.0);
        for v in [&mut self.sum_u, &mut self.sum_a] {
            v.clear();
            v.resize(n, [0.0; D]);
        }
        for v in [&mut self.sum_drho, &mut self.sum_de] {
            v.clear();
            v.resize(n, 0.0);
        }
    }

    /// Σ += w k of the last evaluation (particle i's rates `rate(i)`), whose stage velocities
    /// are `vel`.
    pub(crate) fn accumulate(&mut self, w: f64, rate: impl Fn(usize) -> RatesNd<D>) {
        for i in 0..self.sum_drho.len() {
            let r = rate(i);
            for a in 0..D {
                self.sum_u[i][a] += w * self.vel[i][a];
                self.sum_a[i][a] += w * r.acc[a];
            }
            self.sum_drho[i] += w * r.drho;
            self.sum_de[i] += w * r.de;
        }
    }

    /// The stage y_s = y_n + `cdt` k_{s−1}.
    pub(crate) fn form(&mut self, state: &State<D>, cdt: f64, rate: impl Fn(usize) -> RatesNd<D>) {
        for i in 0..state.len() {
            let r = rate(i);
            for a in 0..D {
                self.pos[i][a] = state.pos[i][a] + cdt * self.vel[i][a];
                self.vel[i][a] = state.vel[i][a] + cdt * r.acc[a];
            }
            self.rho[i] = state.rho[i] + cdt * r.drho;
        }
    }

    /// y_{n+1} = y_n + `h6` Σ_s w_s k_s.
    pub(crate) fn combine(&self, state: &mut State<D>, h6: f64) {
        for i in 0..state.len() {
            for a in 0..D {
                state.pos[i][a] += h6 * self.sum_u[i][a];
                state.vel[i][a] += h6 * self.sum_a[i][a];
            }
            state.rho[i] += h6 * self.sum_drho[i];
            state.e[i] += h6 * self.sum_de[i];
        }
    }

    /// The stage particles: positions, velocities, densities.
    pub(crate) fn particles(&self) -> (&[Vector<D>], &[Vector<D>], &[f64]) {
        (&self.pos, &self.vel, &self.rho)
    }
}

/// The CPU backend of [`SchemeNd`].
pub struct CpuNd<'a, const D: usize> {
    pub scheme: &'a SchemeNd<D>,
    pub ws: &'a mut WorkspaceNd<D>,
    pub stages: &'a mut StagesNd<D>,
}

impl<const D: usize> Backend<D> for CpuNd<'_, D> {
    fn first_stage(
        &mut self,
        state: &State<D>,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError> {
        self.stages.start(state);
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
        let rates = &self.ws.rates;
        self.stages.accumulate(w_prev, |i| rates[i]);
        self.stages.form(state, cdt, |i| rates[i]);
        let s = &*self.stages;
        self.scheme
            .rhs_rig(self.ws, t, rig, &s.pos, &s.vel, &s.rho, &state.mass)
    }

    fn combine(&mut self, state: &mut State<D>, h6: f64, w_last: f64) {
        let rates = &self.ws.rates;
        self.stages.accumulate(w_last, |i| rates[i]);
        self.stages.combine(state, h6);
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
