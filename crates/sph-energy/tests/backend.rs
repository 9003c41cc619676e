//! The integrator's backend seam (docs/architecture.md): a second implementation of
//! `integrator::Backend`, written the plain way (serial loops over whole arrays, its own
//! buffers, the stage sums kept as separate arrays), must give the CPU backend's state bit for
//! bit after steps of a flow that uses every term (dummy walls, δ-SPH, a moving tank on a rig).

use sph_energy::case::{Case, RigSpec, TankSpec};
use sph_energy::integrator::{Backend, Rk4, evaluate, step_on};
use sph_energy::motion::TankSample;
use sph_energy::neighbours::NeighbourError;
use sph_energy::particles::{RigState, State, Vec2};
use sph_energy::scheme::{Powers, Scheme, Workspace};

mod common;

/// The reference backend: y_s and Σ w_s k_s held as plain arrays, updated in one serial loop.
#[derive(Default)]
struct Plain {
    ws: Workspace,
    pos: Vec<Vec2>,
    vel: Vec<Vec2>,
    rho: Vec<f64>,
    sum_u: Vec<Vec2>,
    sum_a: Vec<Vec2>,
    sum_drho: Vec<f64>,
    sum_de: Vec<f64>,
}

impl Plain {
    /// Σ += w k of the last evaluation, whose stage velocities are `vel`.
    fn accumulate(&mut self, w: f64) {
        for i in 0..self.vel.len() {
            let r = *self.ws.rate(i);
            self.sum_u[i][0] += w * self.vel[i][0];
            self.sum_u[i][1] += w * self.vel[i][1];
            self.sum_a[i][0] += w * r.acc[0];
            self.sum_a[i][1] += w * r.acc[1];
            self.sum_drho[i] += w * r.drho;
            self.sum_de[i] += w * r.de;
        }
    }
}

impl Backend for Plain {
    fn first_stage(
        &mut self,
        scheme: &Scheme,
        state: &State,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError> {
        let n = state.len();
        self.vel = state.vel.clone();
        self.pos = vec![[0.0; 2]; n];
        self.rho = vec![0.0; n];
        self.sum_u = vec![[0.0; 2]; n];
        self.sum_a = vec![[0.0; 2]; n];
        self.sum_drho = vec![0.0; n];
        self.sum_de = vec![0.0; n];
        let s = state;
        evaluate(
            scheme,
            &mut self.ws,
            &s.pos,
            &s.vel,
            &s.rho,
            &s.mass,
            s.t,
            s.rig,
        )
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
        self.accumulate(w_prev);
        for i in 0..state.len() {
            let r = *self.ws.rate(i);
            self.pos[i] = [
                state.pos[i][0] + cdt * self.vel[i][0],
                state.pos[i][1] + cdt * self.vel[i][1],
            ];
            self.vel[i] = [
                state.vel[i][0] + cdt * r.acc[0],
                state.vel[i][1] + cdt * r.acc[1],
            ];
            self.rho[i] = state.rho[i] + cdt * r.drho;
        }
        evaluate(
            scheme,
            &mut self.ws,
            &self.pos,
            &self.vel,
            &self.rho,
            &state.mass,
            t,
            rig,
        )
    }

    fn combine(&mut self, state: &mut State, h6: f64, w_last: f64) {
        self.accumulate(w_last);
        for i in 0..state.len() {
            state.pos[i][0] += h6 * self.sum_u[i][0];
            state.pos[i][1] += h6 * self.sum_u[i][1];
            state.vel[i][0] += h6 * self.sum_a[i][0];
            state.vel[i][1] += h6 * self.sum_a[i][1];
            state.rho[i] += h6 * self.sum_drho[i];
            state.e[i] += h6 * self.sum_de[i];
        }
    }
}

fn bits(s: &State) -> Vec<u64> {
    let mut v: Vec<u64> = Vec::new();
    for i in 0..s.len() {
        v.extend(s.pos[i].iter().chain(&s.vel[i]).map(|x| x.to_bits()));
        v.extend([s.rho[i], s.e[i]].map(f64::to_bits));
    }
    v.extend(s.acc.values().map(f64::to_bits));
    v.extend([s.t, s.rig.x, s.rig.v, s.rig.a].map(f64::to_bits));
    v
}

#[test]
fn a_second_backend_gives_the_same_bits() {
    // the dam break with dummy walls and δ-SPH, its tank on a sway spring (every ledger term)
    let mut case: Case = common::load_case("dam_break.toml");
    case.particles.dx *= 2.0;
    case.tank = Some(TankSpec {
        pivot: [0.0, 0.0],
        surge: None,
        heave: None,
        roll: None,
        rig: Some(RigSpec {
            mass: 2.0 * case.fluid.rho0,
            stiffness: 50.0 * case.fluid.rho0,
            damping: 0.5 * case.fluid.rho0,
            x0: 0.01,
            v0: 0.0,
            force: None,
        }),
    });
    let setup = case.build().expect("the case builds");
    assert!(setup.scheme.delta > 0.0 && setup.scheme.walls().name() == "dummy");
    let (mut a, mut b) = (setup.state.clone(), setup.state.clone());
    let (mut rk, mut ws, mut plain) = (Rk4::new(false), Workspace::default(), Plain::default());
    for _ in 0..12 {
        let ia = rk
            .step(
                &setup.scheme,
                &mut ws,
                &mut a,
                &setup.control,
                f64::INFINITY,
            )
            .unwrap();
        let ib = step_on(
            &mut plain,
            &setup.scheme,
            &mut b,
            &setup.control,
            f64::INFINITY,
        )
        .unwrap();
        assert_eq!(ia.dt.to_bits(), ib.dt.to_bits());
        assert_eq!(ia.powers, ib.powers);
    }
    assert!(a.t > 0.0 && a.acc.values().iter().all(|v| v.is_finite()));
    // the terms of the ledger all moved: viscous, wall, δ-SPH, the frame's, the rig's
    for (k, v) in a.acc.values().iter().enumerate() {
        assert!(*v != 0.0, "ledger term {k} stayed 0");
    }
    assert_eq!(bits(&a), bits(&b));
}
