//! A 3D tank riding a structure in its x–z plane (the sway and roll rigs, docs/theory.md §10.4,
//! §11): the structure driven by the walls' load of the evaluation, then the frame's body force.

use super::{SchemeNd, WorkspaceNd, dot, frame_of_planar, span_of, to3};
use crate::motion::{Tank, TankSample};
use crate::particles::{RigState, Vector};
use crate::scheme::Powers;

impl<const D: usize> SchemeNd<D> {
    /// A tank on a rig: the structure's acceleration from the walls' load on the fluid (in tank
    /// axes Σ m a_wall over x, z and its moment about the origin, as the 2D scheme sums them),
    /// then the frame's body force added to every particle's rates with its power P_ext, in
    /// particle order (docs/theory.md §10.3–10.4).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn drive_rig(
        &self,
        tank: &Tank,
        ws: &mut WorkspaceNd<D>,
        t: f64,
        rig: RigState,
        pos: &[Vector<D>],
        vel: &[Vector<D>],
        mass: &[f64],
        pw: &mut Powers,
    ) -> TankSample {
        let g3 = to3(self.physics.gravity);
        let k0 = tank.kinematics(t, rig, [0.0; 2], 0.0);
        let kin = match tank.rig() {
            Some(r) => {
                let f = crate::motion::rotate(k0.theta, pw.wall_force);
                let m_o = pw.wall_moment - crate::motion::cross(tank.pivot, pw.wall_force);
                // a roll rig's equation takes the moment per unit span (the 3D tank is its
                // whole span, checked by the case)
                let per_span = if r.rolls() { 1.0 / span_of(r) } else { 1.0 };
                tank.kinematics(t, rig, [-f[0], -f[1]], -m_o * per_span)
            }
            None => k0,
        };
        let frame = frame_of_planar(&tank.frame(&kin, [g3[0], g3[2]]), &kin);
        let (mut p_ext, mut dek, mut max_acc) = (0.0, 0.0, 0.0f64);
        for i in 0..pos.len() {
            let b = frame.body(to3(pos[i]), to3(vel[i]));
            let r = &mut ws.rates[i];
            for a in 0..D {
                r.acc[a] += b[a];
            }
            let ub: f64 = (0..D).map(|a| vel[i][a] * b[a]).sum();
            p_ext += mass[i] * ub;
            dek += mass[i] * ub;
            max_acc = max_acc.max(dot(r.acc, r.acc));
        }
        pw.budget.ext += p_ext;
        pw.dek_dt += dek;
        pw.max_acc = max_acc;
        // (a roll rig's power is per unit span: the whole span's)
        let p_rig = tank.rig().map_or(0.0, |r| {
            r.power(t, rig) * if r.rolls() { span_of(r) } else { 1.0 }
        });
        let s = TankSample::new(
            tank,
            kin,
            pw.wall_force,
            pw.wall_moment,
            pw.budget.ext,
            p_rig,
        );
        pw.budget.rig = p_rig;
        s
    }
}
