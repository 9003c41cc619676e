//! Moving tanks (docs/theory.md §10): the tank's motion (prescribed surge, heave and roll, or
//! the tank on a structure driven by the fluid, [`rig`]), the non-inertial body force that the
//! scheme adds in the tank frame, and what the tank feels (force, moment, the power it gives the
//! fluid).
//!
//! The fluid is solved in the tank frame: the walls, the cell list and the dummy particles stay
//! where they are, and the motion enters as a body force (eq. 10.1). Moving walls in the lab
//! frame would move the wall particles, their cells and the contact model every stage, and the
//! walls' own kinematics would enter the wall model's extrapolation; the frame change is exact
//! and touches one pass.

pub mod rig;
mod signal;
pub mod six_dof;

pub use rig::{Rig, RollRig, SwayRig};
pub use signal::{Signal, Spline};

use crate::particles::{RigState, Vec2};

/// Steps per shortest period of a tank's motion (docs/theory.md §4.3): RK4's phase error of an
/// oscillator is (ωΔt)⁵/120 a step, 3e-7 a period at 50 steps.
pub const MOTION_STEPS: f64 = 50.0;

/// J v: v turned by +90° in the (x, z) plane (x towards z). A rotation rate Ω (positive from x
/// towards z) acts as Ω × v = Ω J v.
#[inline]
pub fn perp(v: Vec2) -> Vec2 {
    [-v[1], v[0]]
}

/// R(θ) v: v in tank axes turned into lab axes (the tank turned by θ from x towards z).
#[inline]
pub fn rotate(theta: f64, v: Vec2) -> Vec2 {
    let (s, c) = theta.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// The 2D cross product a × b = a_x b_z − a_z b_x (a moment, positive from x towards z).
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// The tank's kinematics at one instant, lab frame: the reference point's displacement,
/// velocity and acceleration, and the roll angle, rate and angular acceleration.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Kinematics {
    pub x: Vec2,
    pub v: Vec2,
    pub a: Vec2,
    pub theta: f64,
    pub omega: f64,
    pub alpha: f64,
}

/// How the tank moves.
#[derive(Debug, Clone, PartialEq)]
pub enum Drive {
    /// Prescribed surge, heave and roll (each may be absent: a fixed degree of freedom).
    Prescribed {
        surge: Option<Signal>,
        heave: Option<Signal>,
        roll: Option<Signal>,
    },
    /// The tank on a structure: a sway spring–mass or a rolling body.
    Rig(Rig),
}

/// The tank: its reference point and its drive.
#[derive(Debug, Clone, PartialEq)]
pub struct Tank {
    pub pivot: Vec2,
    pub drive: Drive,
}

/// The non-inertial frame of one evaluation: what the body force of eq. (10.1) needs, in tank
/// axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub pivot: Vec2,
    /// g_T(t) − g: the turn of gravity in tank axes (zero without roll).
    pub g_turn: Vec2,
    /// The reference point's acceleration in tank axes.
    pub a_pivot: Vec2,
    pub omega: f64,
    pub alpha: f64,
}

/// The apparent gravity of the tank frame at a point at rest in the tank, g + b(r, 0) (eq. 10.1):
/// what the walls' hydrostatic extrapolations and the gauges use (docs/theory.md §10.1). Without
/// a frame (a fixed tank, or one at rest) it is the case's g, bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApparentGravity {
    pub g: Vec2,
    pub frame: Option<Frame>,
}

impl ApparentGravity {
    /// The case's gravity alone (a fixed box).
    pub fn fixed(g: Vec2) -> Self {
        Self { g, frame: None }
    }

    /// g + b(r, 0) at the tank point r.
    #[inline]
    pub fn at(&self, r: Vec2) -> Vec2 {
        match &self.frame {
            None => self.g,
            Some(f) => {
                let b = f.body(r, [0.0; 2]);
                [self.g[0] + b[0], self.g[1] + b[1]]
            }
        }
    }
}

impl Frame {
    /// The body force per unit mass beyond the case's gravity g, at r with velocity u in the
    /// tank frame   (eq. 10.1):
    /// b = (g_T − g) − a_O − Ω̇ J(r − r_O) + Ω² (r − r_O) − 2Ω J u.
    #[inline]
    pub fn body(&self, r: Vec2, u: Vec2) -> Vec2 {
        let rho = [r[0] - self.pivot[0], r[1] - self.pivot[1]];
        let (jr, ju) = (perp(rho), perp(u));
        let w2 = self.omega * self.omega;
        [
            self.g_turn[0] - self.a_pivot[0] - self.alpha * jr[0] + w2 * rho[0]
                - 2.0 * self.omega * ju[0],
            self.g_turn[1] - self.a_pivot[1] - self.alpha * jr[1] + w2 * rho[1]
                - 2.0 * self.omega * ju[1],
        ]
    }

    /// Whether the frame is inertial and gravity unturned (a fixed tank, or one between
    /// motions): the body force is then zero and the pass is skipped.
    pub fn is_rest(&self) -> bool {
        self.g_turn == [0.0; 2]
            && self.a_pivot == [0.0; 2]
            && self.omega == 0.0
            && self.alpha == 0.0
    }
}

/// The tank's kinematics on the rig `r` in the state `s`: a sway rig moves the pivot along x, a
/// roll rig turns the tank about it.
fn rig_kinematics(r: &Rig, s: RigState) -> Kinematics {
    if r.rolls() {
        Kinematics {
            theta: s.x,
            omega: s.v,
            alpha: s.a,
            ..Kinematics::default()
        }
    } else {
        Kinematics {
            x: [s.x, 0.0],
            v: [s.v, 0.0],
            a: [s.a, 0.0],
            ..Kinematics::default()
        }
    }
}

impl Tank {
    /// What of the tank's motion is not finite at t (its table and values), if anything: a
    /// formula or a series that leaves its range, or a structure that has blown up.
    pub fn not_finite(&self, t: f64, s: RigState) -> Option<String> {
        let bad = |v: &[f64]| v.iter().any(|x| !x.is_finite());
        let show = |v: &[f64]| {
            v.iter()
                .map(|&x| crate::text::num(x))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let at = crate::text::num(t);
        match &self.drive {
            Drive::Prescribed { surge, heave, roll } => [
                ("tank.surge", surge),
                ("tank.heave", heave),
                ("tank.roll", roll),
            ]
            .into_iter()
            .find_map(|(name, sig)| {
                let v = sig.as_ref()?.eval(t);
                bad(&v).then(|| {
                    format!(
                        "`{name}` (position, velocity, acceleration) = ({}) at t = {at}: \
                                 the prescribed motion is not finite there",
                        show(&v)
                    )
                })
            }),
            Drive::Rig(r) => {
                for (name, sig) in r.signals() {
                    let v = sig.eval(t);
                    if bad(&v) {
                        return Some(format!(
                            "`{name}` (value, rate, second rate) = ({}) at t = {at}: the \
                             signal is not finite there",
                            show(&v)
                        ));
                    }
                }
                let (table, what, check) = if r.rolls() {
                    (
                        "tank.roll_rig",
                        "(θ, θ', θ'')",
                        "inertia, static_moment and dampers",
                    )
                } else {
                    ("tank.rig", "(X, Ẋ, Ẍ)", "mass, stiffness and damping")
                };
                bad(&[s.x, s.v, s.a]).then(|| {
                    format!(
                        "`{table}`: the structure's {what} = ({}) at t = {at} is not finite \
                         (an unstable structure: check {table}'s {check})",
                        show(&[s.x, s.v, s.a])
                    )
                })
            }
        }
    }

    /// The rig, if the tank is on one.
    pub fn rig(&self) -> Option<&Rig> {
        match &self.drive {
            Drive::Rig(r) => Some(r),
            Drive::Prescribed { .. } => None,
        }
    }

    /// The longest time step that resolves the tank's motion: each prescribed signal's
    /// ([`Signal::max_dt`]), or a fiftieth of the rig's natural period 2π√(m_s/k_s) and its
    /// external force's; infinite for a fixed tank (docs/theory.md §4.3).
    pub fn max_dt(&self) -> f64 {
        let sig = |s: &Option<Signal>| s.as_ref().map_or(f64::INFINITY, Signal::max_dt);
        match &self.drive {
            Drive::Prescribed { surge, heave, roll } => sig(surge).min(sig(heave)).min(sig(roll)),
            Drive::Rig(r) => r.signals().into_iter().map(|(_, s)| s.max_dt()).fold(
                r.natural_period()
                    .map_or(f64::INFINITY, |p| p / MOTION_STEPS),
                f64::min,
            ),
        }
    }

    /// Whether the tank rolls.
    pub fn rolls(&self) -> bool {
        match &self.drive {
            Drive::Prescribed { roll, .. } => roll.is_some(),
            Drive::Rig(r) => r.rolls(),
        }
    }

    /// The kinematics at t. With a rig, the structure's state `s`, the fluid's force on the
    /// tank `fluid_force` (lab axes) and its moment about the pivot `fluid_moment` give the
    /// acceleration; prescribed motions ignore them.
    pub fn kinematics(
        &self,
        t: f64,
        s: RigState,
        fluid_force: Vec2,
        fluid_moment: f64,
    ) -> Kinematics {
        match &self.drive {
            Drive::Prescribed { surge, heave, roll } => {
                let e = |s: &Option<Signal>| s.as_ref().map_or([0.0; 3], |s| s.eval(t));
                let (x, z, th) = (e(surge), e(heave), e(roll));
                Kinematics {
                    x: [x[0], z[0]],
                    v: [x[1], z[1]],
                    a: [x[2], z[2]],
                    theta: th[0],
                    omega: th[1],
                    alpha: th[2],
                }
            }
            Drive::Rig(r) => {
                let a = r.acceleration(t, s, fluid_force, fluid_moment);
                rig_kinematics(r, RigState { a, ..s })
            }
        }
    }

    /// The kinematics of an evaluation at t with the structure at `s`, from the walls' force on
    /// the fluid in tank axes `wall_force` = Σ m a_wall and its moment about the origin
    /// `wall_moment`: on a rig, the liquid's load on the tank (eq. 10.3), −R(θ) Σ m (a − g − b)
    /// and its moment about the pivot, −Σ m (r − r_O) × (a − g − b), the moment taken
    /// `per_span` (a roll rig's equation is per unit span; a 3D tank is its whole span).
    pub fn driven_kinematics(
        &self,
        t: f64,
        s: RigState,
        wall_force: Vec2,
        wall_moment: f64,
        per_span: f64,
    ) -> Kinematics {
        let k0 = self.kinematics(t, s, [0.0; 2], 0.0);
        match self.rig() {
            Some(_) => {
                let f = rotate(k0.theta, wall_force);
                let m_o = wall_moment - cross(self.pivot, wall_force);
                self.kinematics(t, s, [-f[0], -f[1]], -m_o * per_span)
            }
            None => k0,
        }
    }

    /// The kinematics the wall model and the gauges see at t: a prescribed motion's own; for a
    /// rig, the structure's state with its last evaluated acceleration `s.a` (the fluid force
    /// of the present evaluation depends on the walls, so it cannot enter them).
    pub fn wall_kinematics(&self, t: f64, s: RigState) -> Kinematics {
        match &self.drive {
            Drive::Prescribed { .. } => self.kinematics(t, s, [0.0; 2], 0.0),
            Drive::Rig(r) => rig_kinematics(r, s),
        }
    }

    /// The frame of kinematics `k` for the case's gravity `g` (lab axes).
    pub fn frame(&self, k: &Kinematics, g: Vec2) -> Frame {
        let gt = rotate(-k.theta, g);
        Frame {
            pivot: self.pivot,
            g_turn: [gt[0] - g[0], gt[1] - g[1]],
            a_pivot: rotate(-k.theta, k.a),
            omega: k.omega,
            alpha: k.alpha,
        }
    }

    /// The velocity in the lab (tank axes) of the tank's point r: R(−θ)V_O + Ω J(r − r_O).
    #[inline]
    pub fn carried_velocity(&self, k: &Kinematics, r: Vec2) -> Vec2 {
        let v = rotate(-k.theta, k.v);
        let jr = perp([r[0] - self.pivot[0], r[1] - self.pivot[1]]);
        [v[0] + k.omega * jr[0], v[1] + k.omega * jr[1]]
    }

    /// The tank's point r in the lab: r_O + x_O(t) + R(θ)(r − r_O).
    #[inline]
    pub fn lab_position(&self, k: &Kinematics, r: Vec2) -> Vec2 {
        let q = rotate(k.theta, [r[0] - self.pivot[0], r[1] - self.pivot[1]]);
        [self.pivot[0] + k.x[0] + q[0], self.pivot[1] + k.x[1] + q[1]]
    }
}

/// What the tank feels at one evaluation, from the scheme's wall force on the fluid.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TankSample {
    pub kin: Kinematics,
    /// The fluid's force on the tank, lab axes: −R(θ) Σ m (a − g − b)   (eq. 10.3).
    pub force: Vec2,
    /// The fluid's moment on the tank about O: −Σ m (r − r_O) × (a − g − b)   (eq. 10.3).
    pub moment: f64,
    /// P_ext = Σ m u·b, the power of the frame's body force in the tank frame (eq. 10.2).
    pub p_ext: f64,
    /// P_tank = −(F·V_O + M Ω): the power the tank gives the fluid in the lab (eq. 10.4).
    pub p_tank: f64,
    /// The power of the rig's external force and damper (0 without a rig), eq. (10.7).
    pub p_rig: f64,
    /// The rig's acceleration, Ẍ of a sway rig or θ'' of a roll rig (0 without a rig).
    pub rig_a: f64,
}

impl TankSample {
    /// The sample from the wall force on the fluid in tank axes `f_wall` = Σ m (a − g − b), its
    /// moment about the origin `m_wall_origin`, and the body force's power `p_ext`.
    pub fn new(
        tank: &Tank,
        kin: Kinematics,
        f_wall: Vec2,
        m_wall_origin: f64,
        p_ext: f64,
        p_rig: f64,
    ) -> TankSample {
        // about O: Σ (r − r_O) × f = Σ r × f − r_O × Σ f
        let m_o = m_wall_origin - cross(tank.pivot, f_wall);
        let f_lab = rotate(kin.theta, f_wall);
        let force = [-f_lab[0], -f_lab[1]];
        TankSample {
            kin,
            force,
            moment: -m_o,
            p_ext,
            p_tank: -(force[0] * kin.v[0] + force[1] * kin.v[1] - m_o * kin.omega),
            p_rig,
            rig_a: match tank.rig() {
                Some(r) if r.rolls() => kin.alpha,
                Some(_) => kin.a[0],
                None => 0.0,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_force_is_the_lab_acceleration_of_a_particle_fixed_in_the_tank() {
        // a particle at rest in a rolling, surging tank moves in the lab as the tank's point;
        // its lab acceleration, by finite differences of lab_position, is g − (g_T + b) turned
        // into the lab: b must be minus the frame's acceleration at that point
        let tank = Tank {
            pivot: [0.3, 0.1],
            drive: Drive::Prescribed {
                surge: Some(Signal::harmonic(0.2, 1.3, 0.4, 0.0)),
                heave: Some(Signal::harmonic(0.1, 0.7, -0.2, 0.0)),
                roll: Some(Signal::harmonic(0.3, 2.1, 0.9, 0.0)),
            },
        };
        let g = [0.0, -9.81];
        let r = [0.8, -0.4];
        let t = 0.37;
        let h = 1e-4;
        let at =
            |t: f64| tank.lab_position(&tank.kinematics(t, RigState::default(), [0.0; 2], 0.0), r);
        let (a, b, c) = (at(t - h), at(t), at(t + h));
        let acc_lab = [
            (a[0] - 2.0 * b[0] + c[0]) / (h * h),
            (a[1] - 2.0 * b[1] + c[1]) / (h * h),
        ];
        let k = tank.kinematics(t, RigState::default(), [0.0; 2], 0.0);
        let f = tank.frame(&k, g);
        let bf = f.body(r, [0.0; 2]);
        // in tank axes the particle does not accelerate: a_rel = g + b + (the lab force per
        // unit mass that holds it) = 0, and the holding force is acc_lab − g (lab axes)
        let hold = rotate(-k.theta, [acc_lab[0] - g[0], acc_lab[1] - g[1]]);
        for d in 0..2 {
            let sum = g[d] + bf[d] + hold[d];
            assert!(sum.abs() < 1e-5, "component {d}: {sum}");
        }
        // the carried velocity is the lab velocity (tank axes) of that point
        let v_lab = [(c[0] - a[0]) / (2.0 * h), (c[1] - a[1]) / (2.0 * h)];
        let v = rotate(k.theta, tank.carried_velocity(&k, r));
        for d in 0..2 {
            assert!((v[d] - v_lab[d]).abs() < 1e-6);
        }
    }

    #[test]
    fn coriolis_force_does_no_work() {
        let f = Frame {
            pivot: [0.0; 2],
            g_turn: [0.0; 2],
            a_pivot: [0.0; 2],
            omega: 1.7,
            alpha: 0.0,
        };
        let (r, u) = ([0.0; 2], [0.3, -1.1]);
        let b = f.body(r, u);
        assert!((b[0] * u[0] + b[1] * u[1]).abs() < 1e-15);
    }
}
