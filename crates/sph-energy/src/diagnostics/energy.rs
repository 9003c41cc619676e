//! Energy bookkeeping (paper eq. IV.26–IV.34; docs/theory.md §5). All energies are accumulated
//! as differences from t = 0 in f64.

use crate::ledger::Budget;
use crate::motion::Tank;
use crate::particles::State;
use crate::particles::{DIM, Vec2, Vector};
use crate::scheme::Physics;

/// What is fixed at t = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyOrigin<const D: usize = DIM> {
    /// Initial positions (unwrapped), for ΔE_P.
    pub pos0: Vec<Vector<D>>,
    /// E_C(0) (eq. IV.30), for ΔE_C.
    pub e_c0: f64,
    /// E_M0 = E_K0, with E_P(0) := 0 (paper §V).
    pub e_m0: f64,
    /// A moving tank and its lab-frame energies at t = 0 (see [`EnergyOrigin::with_tank`]).
    pub tank: Option<(Tank, LabOrigin)>,
}

/// The lab-frame quantities of a moving tank at t = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabOrigin {
    pub e_k: f64,
    /// Σ m r in the lab.
    pub moment: Vec2,
    pub e_rig: f64,
}

/// The lab-frame budget of a moving tank (docs/theory.md §10.3).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TankEnergies {
    /// ΔE_M in the lab: the change of Σ ½ m |v|² − Σ m g·r with lab velocities and positions.
    pub de_m_lab: f64,
    /// ∫P_tank dt, the work the tank has done on the fluid (eq. 10.4).
    pub w_tank: f64,
    /// E_s − E_s(0) of the rig's structure (0 without one).
    pub de_rig: f64,
    /// ∫(F^ext Ẋ − c_s Ẋ²) dt on the structure (eq. 10.7).
    pub w_rig: f64,
    /// The lab-frame closure divided by the scale (eq. 10.5 or 10.8).
    pub residual_lab: f64,
}

/// (Σ ½ m |v_lab|², Σ m r_lab) of the particles of `state` in `tank` at its time.
fn lab_sums(tank: &Tank, state: &State) -> (f64, Vec2) {
    let k = tank.kinematics(state.t, state.rig, [0.0; 2], 0.0);
    let (mut e, mut mr) = (0.0, [0.0; 2]);
    for ((r, u), &m) in state.pos.iter().zip(&state.vel).zip(&state.mass) {
        let c = tank.carried_velocity(&k, *r);
        let v = [u[0] + c[0], u[1] + c[1]];
        e += 0.5 * m * (v[0] * v[0] + v[1] * v[1]);
        let q = tank.lab_position(&k, *r);
        mr[0] += m * q[0];
        mr[1] += m * q[1];
    }
    (e, mr)
}

fn rig_energy(tank: &Tank, state: &State) -> f64 {
    tank.rig().map_or(0.0, |r| r.energy(state.t, state.rig))
}

/// The energy that normalises the residuals (docs/theory.md §5.2): the largest of E_M0 and the
/// energy exchanged so far, max over the past rows of E_K, |ΔE_P|, |ΔE_C| and |ΔE_{D+B}|. For a
/// wave it is E_M0 (nothing exceeds it); for a flow from rest (a dam break, a driven channel) it
/// is what the flow has moved, so the residual is a fraction of something that happened.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergyScale {
    pub e_m0: f64,
    /// The largest energy exchanged so far.
    pub exchanged: f64,
    /// The largest energy exchanged in the lab by a moving tank (|ΔE_M,lab|, |W_tank|, the
    /// structure's energy), which normalises its lab-frame residual.
    pub lab: f64,
}

impl EnergyScale {
    pub fn new(e_m0: f64) -> Self {
        Self {
            e_m0,
            exchanged: 0.0,
            lab: 0.0,
        }
    }

    /// The scale now.
    pub fn value(&self) -> f64 {
        self.e_m0.max(self.exchanged)
    }

    /// Take the exchanges of `e` into account.
    fn update(&mut self, e: &Energies) {
        for v in [
            e.e_k,
            e.e_p.abs(),
            e.e_c.abs(),
            e.budget.db.abs(),
            e.budget.ext.abs(),
        ] {
            self.exchanged = self.exchanged.max(v);
        }
    }
}

/// The energy terms at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Energies {
    pub t: f64,
    /// E_K = Σ ½ m |u|².
    pub e_k: f64,
    /// ΔE_P = -Σ m g·(r - r0)   (= Σ m g (z - z0) for g = -g ẑ).
    pub e_p: f64,
    /// ΔE_C = E_C(t) - E_C(0)   (eq. IV.30).
    pub e_c: f64,
    /// E_I = Σ m e.
    pub e_i: f64,
    /// ΔE_X = ∫P_X dt of the ledger's terms ([`crate::ledger`]; eq. IV.34).
    pub budget: Budget,
    /// The lab-frame budget of a moving tank.
    pub tank: Option<TankEnergies>,
    /// ΔE_w = E_w − E_w(0), the energy the conserving walls hold (docs/theory.md §3.5; 0 with
    /// other walls): set by the run, which has the scheme.
    pub e_w: f64,
    /// (E_K + ΔE_P + ΔE_C − Σ ΔE_X − E_M0)/scale over the ledger's mechanical terms
    /// (ΔE_{D+B}, ΔE_wall, ΔE_δ, ΔE_ext; eq. IV.33, 10.2).
    pub residual: f64,
    /// (E_K + ΔE_P + E_I − Σ ΔE_X − E_M0)/scale over its internal ones (ΔE_wall, ΔE_δ,
    /// ΔE_ext; eq. IV.32).
    pub residual_internal: f64,
}

/// E_C = c0² Σ m [ln(ρ/ρ0) + ρ0/ρ - 1]   (eq. IV.30), written with ln_1p for accuracy near ρ0.
pub fn compressible_energy<const D: usize>(ph: &Physics<D>, rho: &[f64], mass: &[f64]) -> f64 {
    let c2 = ph.c0 * ph.c0;
    rho.iter()
        .zip(mass)
        .map(|(&r, &m)| {
            let x = (r - ph.rho0) / ph.rho0;
            // ln(1+x) + 1/(1+x) - 1 = ln_1p(x) - x/(1+x)
            m * (x.ln_1p() - x / (1.0 + x))
        })
        .sum::<f64>()
        * c2
}

/// E_K = Σ ½ m |u|²   (eq. IV.26), |u|² summed from the first axis on.
pub fn kinetic_energy<const D: usize>(vel: &[Vector<D>], mass: &[f64]) -> f64 {
    vel.iter()
        .zip(mass)
        .map(|(u, &m)| 0.5 * m * norm2(*u))
        .sum()
}

/// |u|², summed from the first axis on (in 2D u_x² + u_z², the order the budget has always had).
#[inline(always)]
fn norm2<const D: usize>(u: Vector<D>) -> f64 {
    let mut s = u[0] * u[0];
    for k in 1..D {
        s += u[k] * u[k];
    }
    s
}

impl<const D: usize> EnergyOrigin<D> {
    /// The origin of `state` (E_M0 = E_K(0), E_C(0), the positions); no tank.
    pub fn new(state: &State<D>, ph: &Physics<D>) -> Self {
        let e_m0 = kinetic_energy(&state.vel, &state.mass);
        let e_c0 = compressible_energy(ph, &state.rho, &state.mass);
        Self {
            pos0: state.pos.clone(),
            e_c0,
            e_m0,
            tank: None,
        }
    }

    /// The energies of the tank frame (eq. IV.33 with ΔE_ext).
    pub fn frame_energies(
        &self,
        state: &State<D>,
        ph: &Physics<D>,
        scale: &mut EnergyScale,
    ) -> Energies {
        let g = ph.gravity;
        let e_k = kinetic_energy(&state.vel, &state.mass);
        let e_p = -state
            .pos
            .iter()
            .zip(&self.pos0)
            .zip(&state.mass)
            .map(|((r, r0), &m)| m * dot_delta(g, *r, *r0))
            .sum::<f64>();
        let e_c = compressible_energy(ph, &state.rho, &state.mass) - self.e_c0;
        let e_i = state.e.iter().zip(&state.mass).map(|(e, m)| e * m).sum();
        let a = state.acc;
        let mut e = Energies {
            t: state.t,
            e_k,
            e_p,
            e_c,
            e_i,
            budget: a,
            tank: None,
            residual: 0.0,
            residual_internal: 0.0,
            e_w: 0.0,
        };
        scale.update(&e);
        let s = scale.value();
        if s > 0.0 {
            // (IV.33) and (IV.32), the terms in the ledger's order (the δ-SPH and the frame's
            // terms after the paper's: subtracting their zeros leaves its sums as they were)
            e.residual = (a.less(e_k + e_p + e_c, |t| t.mechanical) - self.e_m0) / s;
            e.residual_internal = (a.less(e_k + e_p + e_i, |t| t.internal) - self.e_m0) / s;
        }
        e
    }
}

impl EnergyOrigin {
    /// The origin with the lab-frame budget of `tank` (`state` the initial state).
    pub fn with_tank(mut self, tank: Option<&Tank>, state: &State) -> Self {
        self.tank = tank.map(|t| {
            let (e_k, moment) = lab_sums(t, state);
            let e_rig = rig_energy(t, state);
            (t.clone(), LabOrigin { e_k, moment, e_rig })
        });
        self
    }

    /// All energy terms of `state`, its exchanges taken into `scale`, the residuals divided by
    /// the scale (zero while nothing has been exchanged: every term is then zero).
    pub fn energies(&self, state: &State, ph: &Physics, scale: &mut EnergyScale) -> Energies {
        let mut e = self.frame_energies(state, ph, scale);
        if let Some((tank, o)) = &self.tank {
            let g = ph.gravity;
            let a = state.acc;
            let (e_k, mr) = lab_sums(tank, state);
            let de_p = -(g[0] * (mr[0] - o.moment[0]) + g[1] * (mr[1] - o.moment[1]));
            let de_m_lab = e_k - o.e_k + de_p;
            let de_rig = rig_energy(tank, state) - o.e_rig;
            // (10.5) prescribed: the tank's work comes in; (10.8) on a rig: the structure's
            // energy and the work of its external force and damper
            let work = if tank.rig().is_some() {
                a.rig - de_rig
            } else {
                a.tank
            };
            for v in [o.e_rig, a.tank.abs(), de_m_lab.abs()] {
                scale.lab = scale.lab.max(v);
            }
            let s = scale.value().max(scale.lab);
            // ΔE_C less what the liquid lost (ΔE_{D+B}, ΔE_wall, ΔE_δ)
            let lost = a.less(e.e_c, |t| t.is_loss());
            e.tank = Some(TankEnergies {
                de_m_lab,
                w_tank: a.tank,
                de_rig,
                w_rig: a.rig,
                residual_lab: if s > 0.0 {
                    (de_m_lab + lost - work) / s
                } else {
                    0.0
                },
            });
        }
        e
    }
}

/// g·(r − r0), summed from the first axis on.
#[inline(always)]
fn dot_delta<const D: usize>(g: Vector<D>, r: Vector<D>, r0: Vector<D>) -> f64 {
    let mut s = g[0] * (r[0] - r0[0]);
    for k in 1..D {
        s += g[k] * (r[k] - r0[k]);
    }
    s
}
