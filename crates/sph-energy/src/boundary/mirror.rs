//! The mirrored-ghost wall model (docs/theory.md §3.2) for the planar walls of the box: every
//! fluid particle within the kernel support of a wall is mirrored across it at every
//! right-hand-side evaluation (corner ghosts across two walls).
//!
//! A ghost carries two velocities: the free-slip mirror, used in the continuity equation and the
//! pressure term, and the viscous-term velocity, which is the antisymmetric value -u for a no-slip
//! wall (u_g = 2 u_wall - u_i with u_wall = 0) and the mirror for a free-slip wall. Ghost pressures
//! get the hydrostatic correction p_g = p_i + ρ0 g·(r_g - r_i), with g the apparent gravity of the
//! tank frame at the wall point (docs/theory.md §10.1).

use super::{GhostParams, Ghosts, Wall};
use crate::particles::Vec2;

/// Mirror every fluid particle closer than the kernel support to a wall (docs/theory.md §3.2), including the
/// doubly-mirrored corner ghosts where two walls of different axes are both within reach.
///
/// `p` holds the fluid pressures. Ghosts are rebuilt at every right-hand-side evaluation.
pub fn build_ghosts(
    walls: &[Wall],
    params: &GhostParams,
    pos: &[Vec2],
    vel: &[Vec2],
    p: &[f64],
    mass: &[f64],
    out: &mut Ghosts,
) {
    out.clear();
    if walls.is_empty() {
        return;
    }
    let mut near: Vec<usize> = Vec::with_capacity(walls.len());
    for i in 0..pos.len() {
        near.clear();
        for (w, wall) in walls.iter().enumerate() {
            let d = (pos[i][wall.axis] - wall.position) * wall.inward;
            if d < params.support {
                near.push(w);
            }
        }
        // Single mirrors.
        for &w in &near {
            push_ghost(&[walls[w]], params, i, pos, vel, p, mass, out);
        }
        // Corner mirrors (two walls on different axes).
        for a in 0..near.len() {
            for b in a + 1..near.len() {
                let (wa, wb) = (walls[near[a]], walls[near[b]]);
                if wa.axis != wb.axis {
                    push_ghost(&[wa, wb], params, i, pos, vel, p, mass, out);
                }
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn push_ghost(
    mirrors: &[Wall],
    params: &GhostParams,
    i: usize,
    pos: &[Vec2],
    vel: &[Vec2],
    p: &[f64],
    mass: &[f64],
    out: &mut Ghosts,
) {
    let mut rg = pos[i];
    let mut um = vel[i];
    let mut uv = vel[i];
    for wall in mirrors {
        let a = wall.axis;
        rg[a] = 2.0 * wall.position - rg[a];
        // free-slip mirror: normal component reversed (docs/theory.md §3.2)
        um[a] = -um[a];
        if wall.no_slip {
            // antisymmetric no-slip value u_g = 2 u_wall - u = -u (docs/theory.md §3.2)
            uv = [-uv[0], -uv[1]];
        } else {
            uv[a] = -uv[a];
        }
    }
    // Hydrostatic correction p_g = p_i + ρ0 g·(r_g - r_i)  (docs/theory.md §3.2), g at the
    // wall point between the two (§10.1)
    let g = params
        .gravity
        .at([0.5 * (rg[0] + pos[i][0]), 0.5 * (rg[1] + pos[i][1])]);
    let pg = p[i] + params.rho0 * (g[0] * (rg[0] - pos[i][0]) + g[1] * (rg[1] - pos[i][1]));
    out.pos.push(rg);
    out.vel_mirror.push(um);
    out.vel_viscous.push(uv);
    out.p.push(pg);
    out.rho
        .push(crate::physics::density(params.c0, params.rho0, pg));
    out.mass.push(mass[i]);
    out.parent.push(i);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::{Domain, Side};
    use crate::motion::ApparentGravity;

    fn tank() -> Domain {
        Domain {
            lo: [0.0, -1.0],
            hi: [2.0, 0.0],
            sides: [[Side::NoSlip, Side::FreeSlip], [Side::NoSlip, Side::Open]],
        }
    }

    #[test]
    fn ghosts_mirror_velocities_and_pressure() {
        let d = tank();
        let walls = d.walls();
        assert_eq!(walls.len(), 3);
        let params = GhostParams {
            support: 0.2,
            rho0: 1.0,
            c0: 10.0,
            gravity: ApparentGravity::fixed([0.0, -1.0]),
        };
        // near the bottom-left corner: two single mirrors and one corner mirror
        let pos = vec![[0.05, -0.95], [1.0, -0.5]];
        let vel = vec![[0.3, 0.4], [1.0, 1.0]];
        let p = vec![0.95, 0.5];
        let mass = vec![0.01, 0.01];
        let mut g = Ghosts::default();
        build_ghosts(&walls, &params, &pos, &vel, &p, &mass, &mut g);
        assert_eq!(g.len(), 3);
        // left wall x = 0 (no-slip)
        assert_eq!(g.pos[0], [-0.05, -0.95]);
        assert_eq!(g.vel_mirror[0], [-0.3, 0.4]);
        assert_eq!(g.vel_viscous[0], [-0.3, -0.4]);
        assert!((g.p[0] - 0.95).abs() < 1e-15); // no hydrostatic change sideways
        // bottom z = -1 (no-slip): z_g = -1.05, p_g = p + ρ0 g (z_i - z_g) = 0.95 + 0.1
        assert!((g.pos[1][1] + 1.05).abs() < 1e-15);
        assert!((g.p[1] - 1.05).abs() < 1e-14);
        assert!((g.rho[1] - (1.0 + 1.05 / 100.0)).abs() < 1e-15);
        assert_eq!(g.vel_mirror[1], [0.3, -0.4]);
        // corner: point reflection
        assert!((g.pos[2][0] + 0.05).abs() < 1e-15 && (g.pos[2][1] + 1.05).abs() < 1e-15);
        assert_eq!(g.vel_mirror[2], [-0.3, -0.4]);
        assert!(g.parent.iter().all(|&k| k == 0));
    }
}
