//! The integrator's backend seam (docs/architecture.md): a second implementation of
//! `integrator::Backend`, written the plain way (serial loops over whole arrays, its own
//! buffers, the stage sums kept as separate arrays), must give the CPU backend's state bit for
//! bit after steps of a flow that uses every term (dummy walls, δ-SPH, a moving tank on a rig);
//! and the one RK4 (`step_on`) drives a backend in three dimensions at its order.

use sph_energy::case::{Case, RigSpec, TankSpec};
use sph_energy::integrator::{Backend, Rk4, StepRule, TimeStepControl, evaluate, step_on};
use sph_energy::ledger::Budget;
use sph_energy::motion::TankSample;
use sph_energy::neighbours::NeighbourError;
use sph_energy::particles::{RigState, State, Vec2};
use sph_energy::scheme::{Powers, Scheme, Workspace};

mod common;

/// The reference backend: y_s and Σ w_s k_s held as plain arrays, updated in one serial loop.
struct Plain<'a> {
    scheme: &'a Scheme,
    ws: Workspace,
    pos: Vec<Vec2>,
    vel: Vec<Vec2>,
    rho: Vec<f64>,
    sum_u: Vec<Vec2>,
    sum_a: Vec<Vec2>,
    sum_drho: Vec<f64>,
    sum_de: Vec<f64>,
}

impl<'a> Plain<'a> {
    fn new(scheme: &'a Scheme) -> Self {
        Self {
            scheme,
            ws: Workspace::default(),
            pos: Vec::new(),
            vel: Vec::new(),
            rho: Vec::new(),
            sum_u: Vec::new(),
            sum_a: Vec::new(),
            sum_drho: Vec::new(),
            sum_de: Vec::new(),
        }
    }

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

impl Backend for Plain<'_> {
    fn first_stage(
        &mut self,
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
            self.scheme,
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
            self.scheme,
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
    // the dam break with dummy walls and δ-LES-SPH (its diffusion and its eddy viscosity), its
    // tank on a sway spring (every ledger term)
    let mut case: Case = common::load_case("dam_break.toml");
    case.particles.dx *= 2.0;
    case.delta_sph = None;
    case.les = Some(sph_energy::case::LesSpec {
        c_s: 0.12,
        c_delta: 1.5,
        filter: 2.0,
        cap: 0.2,
    });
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
        roll_rig: None,
    });
    case.faces = Some(sph_energy::case::FacesSpec {
        gap: 0.2,
        omega: 3.0,
    });
    let setup = case.build().expect("the case builds");
    assert!(setup.scheme.les.is_some() && setup.scheme.walls().name() == "dummy");
    let (mut a, mut b) = (setup.state.clone(), setup.state.clone());
    let (mut rk, mut ws) = (Rk4::new(false), Workspace::default());
    let mut plain = Plain::new(&setup.scheme);
    let rule = StepRule::of(&setup.scheme);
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
        let ib = step_on(&mut plain, &rule, &mut b, &setup.control, f64::INFINITY).unwrap();
        assert_eq!(ia.dt.to_bits(), ib.dt.to_bits());
        assert_eq!(ia.powers, ib.powers);
    }
    assert!(a.t > 0.0 && a.acc.values().iter().all(|v| v.is_finite()));
    // the terms of the ledger all moved: viscous, wall, δ, the frame's, the rig's, sub-grid, faces'
    for (k, v) in a.acc.values().iter().enumerate() {
        assert!(*v != 0.0, "ledger term {k} stayed 0");
    }
    assert_eq!(bits(&a), bits(&b));
}

/// A backend in three dimensions whose right-hand side is known: each particle an anisotropic
/// oscillator, a = −(1, 4, 9) ⊙ r, with Dρ/Dt = −ρ and ė = |u|². The one RK4 must advance it
/// at fourth order.
struct Oscillators {
    stage: State<3>,
    sums: Vec<([f64; 3], [f64; 3], f64, f64)>,
}

const STIFFNESS: [f64; 3] = [1.0, 4.0, 9.0];

impl Oscillators {
    fn rates(s: &State<3>, i: usize) -> ([f64; 3], [f64; 3], f64, f64) {
        let (r, u) = (s.pos[i], s.vel[i]);
        let acc = std::array::from_fn(|a| -STIFFNESS[a] * r[a]);
        (u, acc, -s.rho[i], u.iter().map(|x| x * x).sum())
    }

    fn add(&mut self, w: f64) {
        for i in 0..self.stage.len() {
            let (u, a, drho, de) = Self::rates(&self.stage, i);
            let s = &mut self.sums[i];
            for k in 0..3 {
                s.0[k] += w * u[k];
                s.1[k] += w * a[k];
            }
            s.2 += w * drho;
            s.3 += w * de;
        }
    }
}

impl Backend<3> for Oscillators {
    fn first_stage(
        &mut self,
        state: &State<3>,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError> {
        self.stage = state.clone();
        self.sums = vec![([0.0; 3], [0.0; 3], 0.0, 0.0); state.len()];
        Ok((Powers::default(), None))
    }

    fn next_stage(
        &mut self,
        state: &State<3>,
        cdt: f64,
        w_prev: f64,
        _t: f64,
        _rig: RigState,
    ) -> Result<(Powers, Option<TankSample>), NeighbourError> {
        self.add(w_prev);
        let mut next = state.clone();
        for i in 0..state.len() {
            let (u, a, drho, _) = Self::rates(&self.stage, i);
            for k in 0..3 {
                next.pos[i][k] += cdt * u[k];
                next.vel[i][k] += cdt * a[k];
            }
            next.rho[i] += cdt * drho;
        }
        self.stage = next;
        Ok((Powers::default(), None))
    }

    fn combine(&mut self, state: &mut State<3>, h6: f64, w_last: f64) {
        self.add(w_last);
        for (i, s) in self.sums.iter().enumerate() {
            for k in 0..3 {
                state.pos[i][k] += h6 * s.0[k];
                state.vel[i][k] += h6 * s.1[k];
            }
            state.rho[i] += h6 * s.2;
            state.e[i] += h6 * s.3;
        }
    }
}

/// The largest error against the exact solution at t = 1 after `n` equal steps.
fn oscillator_error(n: usize) -> f64 {
    let r0 = [[0.3, -0.2, 0.1], [-0.1, 0.25, 0.4]];
    let mut state = State::<3> {
        pos: r0.to_vec(),
        vel: vec![[0.0; 3]; 2],
        rho: vec![1.0; 2],
        e: vec![0.0; 2],
        mass: vec![1.0; 2],
        id: vec![0, 1],
        t: 0.0,
        acc: Budget::default(),
        rig: RigState::default(),
    };
    // the rule's own Δt (C_a h/c0 = 1.5) is longer than the steps asked for
    let rule = StepRule {
        h: 1.0,
        c0: 1.0,
        nu: 0.0,
        rig: false,
    };
    let mut backend = Oscillators {
        stage: state.clone(),
        sums: Vec::new(),
    };
    let dt = 1.0 / n as f64;
    for _ in 0..n {
        let info = step_on(
            &mut backend,
            &rule,
            &mut state,
            &TimeStepControl::default(),
            dt,
        )
        .unwrap();
        assert_eq!(info.dt, dt);
    }
    let mut err: f64 = (state.t - 1.0).abs();
    for (i, r) in r0.iter().enumerate() {
        for k in 0..3 {
            let w = STIFFNESS[k].sqrt();
            err = err.max((state.pos[i][k] - r[k] * w.cos()).abs());
            err = err.max((state.vel[i][k] + r[k] * w * w.sin()).abs());
        }
        err = err.max((state.rho[i] - (-1.0f64).exp()).abs());
        // e = ∫|u|² dt = Σ_k r_k² w_k² (1/2 − sin 2w_k/(4 w_k)) at t = 1
        let e: f64 = (0..3)
            .map(|k| {
                let w = STIFFNESS[k].sqrt();
                r[k] * r[k] * w * w * (0.5 - (2.0 * w).sin() / (4.0 * w))
            })
            .sum();
        err = err.max((state.e[i] - e).abs());
    }
    err
}

#[test]
fn the_one_rk4_advances_a_three_dimensional_backend_at_fourth_order() {
    let (coarse, fine) = (oscillator_error(20), oscillator_error(40));
    let order = (coarse / fine).log2();
    assert!(coarse < 1e-4, "error {coarse} at 20 steps");
    assert!((3.8..4.3).contains(&order), "observed order {order}");
}
