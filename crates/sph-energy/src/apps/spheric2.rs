//! SPHERIC test 2, the 3D dam break against a box (Kleefsman, Fekken, Veldman, Iwanowski &
//! Buchner 2005, J. Comput. Phys. 206; the MARIN experiment): its geometry, gauges and initial
//! state for the scheme in 3D ([`crate::scheme::nd`]). Metres; x along the tank from the wall the
//! water runs towards, y across, z up.

use crate::boundary::walls_nd::{Cuboid, WallsNd};
use crate::case::three_d::{Gauge3d, Setup3d};
use crate::domain::{Domain, Side};
use crate::kernel::WendlandC2;
use crate::ledger::Budget;
use crate::particles::{State, Vector};
use crate::scheme::Physics;
use crate::scheme::nd::SchemeNd;
use std::sync::Arc;

/// The tank, 3.22 × 1 × 1, open roof.
pub const TANK: Vector<3> = [3.22, 1.0, 1.0];
/// The water column at rest: x ∈ [1.992, 3.22], the tank's width, 0.55 deep.
pub const COLUMN_X: [f64; 2] = [1.992, 3.22];
pub const DEPTH: f64 = 0.55;
/// The box on the floor: 0.161 × 0.403 × 0.161, centred 0.744 from x = 0 and in y.
pub const BOX_LO: Vector<3> = [0.6635, 0.2985, 0.0];
pub const BOX_HI: Vector<3> = [0.8245, 0.7015, 0.161];
/// The height probes H1–H4 (vertical lines at mid-width).
pub const HEIGHTS: [(&str, f64); 4] = [("H1", 0.496), ("H2", 0.992), ("H3", 1.488), ("H4", 2.638)];
/// The sensors' y: 0.176 from the box's side at y = 0.2985.
pub const SENSOR_Y: f64 = 0.2985 + 0.176;
/// P1–P4 on the box's face towards the water (x = 0.8245) at these heights, P5–P8 on its top
/// (z = 0.161) at these x.
pub const FRONT_Z: [f64; 4] = [0.021, 0.061, 0.101, 0.141];
pub const TOP_X: [f64; 4] = [0.8035, 0.7635, 0.7235, 0.6835];

/// The run's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spheric2 {
    /// Particles over the column's 0.55 m depth (Δx = 0.55/n).
    pub per_column: usize,
    /// h/Δx (2: the cubic lattice settles, tests/three_d.rs).
    pub h_over_dx: f64,
    /// Sound speed; 10 × √(2 g D) = 32.9 m/s by default (Mach 0.1 for the front's speed).
    pub c0: f64,
    /// δ-SPH's δ (0: none).
    pub delta: f64,
}

impl Default for Spheric2 {
    fn default() -> Self {
        Self {
            per_column: 20,
            h_over_dx: 2.0,
            c0: 10.0 * (2.0 * 9.81 * DEPTH).sqrt(),
            delta: 0.1,
        }
    }
}

/// A sensor: its name and position.
pub type Sensor = (String, Vector<3>);

impl Spheric2 {
    pub fn dx(&self) -> f64 {
        DEPTH / self.per_column as f64
    }

    /// The run's setup: [`Spheric2::build`] with the gauges H1–H4 (by position) and P1–P8.
    pub fn setup(&self) -> Setup3d {
        let (scheme, state) = self.build();
        let mut gauges: Vec<Gauge3d> = HEIGHTS
            .iter()
            .map(|&(name, x)| Gauge3d::Height {
                name: name.into(),
                x,
                y: 0.5,
                floor: 0.0,
                top: TANK[2],
            })
            .collect();
        gauges.extend(
            Self::sensors()
                .into_iter()
                .map(|(name, at)| Gauge3d::Pressure { name, at }),
        );
        Setup3d {
            scheme,
            state,
            dx: self.dx(),
            gauges,
        }
    }

    /// The scheme (water: ρ 1000, ν 1e-6, g 9.81; no-slip dummy walls, the box a solid) and
    /// the state at rest: the column on the lattice, compressible hydrostatic density
    /// (docs/theory.md §4.4), masses ρ Δx³.
    pub fn build(&self) -> (SchemeNd<3>, State<3>) {
        let dx = self.dx();
        let mut sides = [[Side::NoSlip; 2]; 3];
        sides[2][1] = Side::Open;
        let domain = Domain {
            lo: [0.0; 3],
            hi: TANK,
            sides,
        };
        let kernel = WendlandC2::new(self.h_over_dx * dx, 3);
        let layers = WallsNd::<3>::layers_for(kernel.support(), dx);
        let mut walls = WallsNd::for_box(&domain, dx, layers);
        walls.add_cuboid(
            Cuboid {
                name: "box".into(),
                lo: BOX_LO,
                hi: BOX_HI,
                no_slip: true,
            },
            &domain,
            layers,
        );
        let (rho0, g) = (1000.0, 9.81);
        let scheme = SchemeNd {
            delta: self.delta,
            walls: Some(Arc::new(walls)),
            ..SchemeNd::new(
                kernel,
                Physics::new(rho0, self.c0, 1e-6, [0.0, 0.0, -g]),
                domain,
            )
        };
        let len = [COLUMN_X[1] - COLUMN_X[0], TANK[1], DEPTH];
        let n = len.map(|l| (l / dx).round() as usize);
        let step: [f64; 3] = std::array::from_fn(|a| len[a] / n[a] as f64);
        let mut st = State::<3> {
            pos: vec![],
            vel: vec![],
            rho: vec![],
            e: vec![],
            mass: vec![],
            id: vec![],
            t: 0.0,
            acc: Budget::default(),
            rig: Default::default(),
        };
        let c0 = self.c0;
        for i in 0..n[0] {
            for j in 0..n[1] {
                for k in 0..n[2] {
                    let r = [
                        COLUMN_X[0] + (i as f64 + 0.5) * step[0],
                        (j as f64 + 0.5) * step[1],
                        (k as f64 + 0.5) * step[2],
                    ];
                    // p = ρ0 c0² (exp(−g (z − D)/c0²) − 1): the compressible hydrostatic state
                    let p = rho0 * c0 * c0 * ((-g * (r[2] - DEPTH) / (c0 * c0)).exp() - 1.0);
                    let rho = crate::physics::density(c0, rho0, p);
                    st.id.push(st.pos.len() as u64);
                    st.pos.push(r);
                    st.vel.push([0.0; 3]);
                    st.rho.push(rho);
                    st.e.push(0.0);
                    st.mass.push(rho * step[0] * step[1] * step[2]);
                }
            }
        }
        (scheme, st)
    }

    /// The pressure sensors P1–P8 (on the box's faces).
    pub fn sensors() -> Vec<Sensor> {
        let front = FRONT_Z
            .iter()
            .enumerate()
            .map(|(k, &z)| (format!("P{}", k + 1), [BOX_HI[0], SENSOR_Y, z]));
        let top = TOP_X
            .iter()
            .enumerate()
            .map(|(k, &x)| (format!("P{}", k + 5), [x, SENSOR_Y, BOX_HI[2]]));
        front.chain(top).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_column_holds_the_measured_water_and_the_box_is_a_solid() {
        let s = Spheric2 {
            per_column: 8,
            ..Spheric2::default()
        };
        let (scheme, st) = s.build();
        // the column's mass: ρ0 V compressed by the mean hydrostatic head, ρ0 V (1 + g D/(2 c0²))
        // to first order
        let m: f64 = st.mass.iter().sum();
        let v = (COLUMN_X[1] - COLUMN_X[0]) * TANK[1] * DEPTH;
        let expect = 1000.0 * v * (1.0 + 9.81 * DEPTH / (2.0 * s.c0 * s.c0));
        assert!((m / expect - 1.0).abs() < 1e-4, "{m} {expect}");
        let w = scheme.walls.as_ref().unwrap();
        assert_eq!(w.cuboids.len(), 1);
        assert_eq!(w.solid_at([0.75, 0.5, 0.1]), Some(0));
        assert!(st.pos.iter().all(|&p| w.solid_at(p).is_none()));
        assert_eq!(Spheric2::sensors().len(), 8);
    }
}
