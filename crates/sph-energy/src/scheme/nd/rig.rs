//! A tank moving in its x–z plane (a 2D case's moving tank, a 3D tank on the sway or roll rig,
//! docs/theory.md §10, §11): the structure driven by the walls' load of the evaluation, then the
//! frame's body force. The two halves are apart so that a domain decomposition sums the load
//! over its ranks before any rank adds the body force.

use super::{Frame3, PowersSum, SchemeNd, WorkspaceNd, dot, to3};
use crate::motion::{Kinematics, Tank, TankSample};
use crate::particles::{RigState, Vector};
use crate::scheme::Powers;

/// A roll rig's span in `D` dimensions: the factor between the whole tank's moment and power
/// and the rig's per-unit-span ones (1 for a sway rig, and in 2D, whose quantities are per
/// unit span already).
pub(super) fn span_of<const D: usize>(r: &crate::motion::Rig) -> f64 {
    match r {
        crate::motion::Rig::Roll(rr) if D == 3 => rr.span,
        _ => 1.0,
    }
}

/// A vector of a planar tank's x–z plane in `D` dimensions: in 3D its x and z; a 2D case's
/// plane is the x–y plane of the 3D frame (its z the second axis).
fn of_plane<const D: usize>(a: [f64; 2]) -> Vector<3> {
    if D == 2 {
        [a[0], a[1], 0.0]
    } else {
        [a[0], 0.0, a[1]]
    }
}

/// A planar tank's frame (x–z plane) as a 3D one: the roll Ω from x towards z is −Ω about y in
/// 3D, +Ω about z in a 2D case's plane.
pub fn frame_of_planar<const D: usize>(
    f: &crate::motion::Frame,
    k: &crate::motion::Kinematics,
) -> Frame3 {
    let v = crate::motion::rotate(-k.theta, k.v);
    let turn = |w: f64| {
        if D == 2 {
            [0.0, 0.0, w]
        } else {
            [0.0, -w, 0.0]
        }
    };
    Frame3 {
        pivot: of_plane::<D>(f.pivot),
        g_turn: of_plane::<D>(f.g_turn),
        a_pivot: of_plane::<D>(f.a_pivot),
        v_pivot: of_plane::<D>(v),
        omega: turn(f.omega),
        alpha: turn(f.alpha),
    }
}

impl<const D: usize> SchemeNd<D> {
    /// The tank's kinematics at `t` with the structure at `rig`: on a rig its acceleration from
    /// the walls' load on the fluid `pw` (in tank axes Σ m a_wall over x, z and its moment about
    /// the origin, every particle's, eq. 10.3), as the 2D scheme takes it.
    pub fn planar_kinematics(&self, tank: &Tank, t: f64, rig: RigState, pw: &Powers) -> Kinematics {
        // (a 3D tank is a roll rig's whole span, checked by the case)
        let per_span = tank.rig().map_or(1.0, |r| 1.0 / span_of::<D>(r));
        tank.driven_kinematics(t, rig, pw.wall_force, pw.wall_moment, per_span)
    }

    /// The frame's body force of `kin` (eq. 10.1) added to the rates of the particles `owned`
    /// (all without it), and the sums of its power P_ext (also dE_K/dt's share) with the
    /// accelerations' largest square after it.
    #[allow(clippy::too_many_arguments)]
    pub fn add_planar_body(
        &self,
        tank: &Tank,
        kin: &Kinematics,
        ws: &mut WorkspaceNd<D>,
        pos: &[Vector<D>],
        vel: &[Vector<D>],
        mass: &[f64],
        owned: Option<&[bool]>,
    ) -> PowersSum {
        let frame = frame_of_planar::<D>(&tank.frame(kin, self.plane_gravity()), kin);
        let mut sum = PowersSum::default();
        for i in 0..pos.len() {
            if owned.is_some_and(|w| !w[i]) {
                continue;
            }
            let b = frame.body(to3(pos[i]), to3(vel[i]));
            let r = &mut ws.rates[i];
            for a in 0..D {
                r.acc[a] += b[a];
            }
            let p = mass[i] * (0..D).map(|a| vel[i][a] * b[a]).sum::<f64>();
            let mut one = Powers::default();
            one.budget.ext = p;
            one.dek_dt = p;
            one.max_acc = dot(r.acc, r.acc);
            sum.push(&one);
        }
        sum
    }

    /// What the tank feels, with the body force's sums `body` (every particle's) added to the
    /// pass's powers `pw` (the accelerations' maximum taken anew, still squared).
    pub fn planar_sample(
        &self,
        tank: &Tank,
        kin: Kinematics,
        t: f64,
        rig: RigState,
        body: &PowersSum,
        pw: &mut Powers,
    ) -> TankSample {
        let b = body.value();
        pw.budget.ext += b.budget.ext;
        pw.dek_dt += b.dek_dt;
        pw.max_acc = b.max_acc;
        // (a roll rig's power is per unit span: the whole span's)
        let p_rig = tank
            .rig()
            .map_or(0.0, |r| r.power(t, rig) * span_of::<D>(r));
        pw.budget.rig = p_rig;
        TankSample::new(
            tank,
            kin,
            pw.wall_force,
            pw.wall_moment,
            pw.budget.ext,
            p_rig,
        )
    }
}
