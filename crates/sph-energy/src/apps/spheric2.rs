//! SPHERIC test 2, the 3D dam break against a box (Kleefsman, Fekken, Veldman, Iwanowski &
//! Buchner 2005, J. Comput. Phys. 206; the MARIN experiment): its geometry, gauges and initial
//! state for the scheme in 3D ([`crate::scheme::nd`]). Metres; x along the tank from the wall the
//! water runs towards, y across, z up.

use crate::case::three_d::{
    Case3d, Delta3dSpec, Domain3dSpec, Fluid3dSpec, Particles3dSpec, Probe3dSpec, Region3dSpec,
    Setup3d, Solid3dSpec, Time3dSpec,
};
use crate::domain::Side;
use crate::particles::{State, Vector};
use crate::scheme::nd::SchemeNd;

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

    /// The run as a 3D case file's content (what cases/spheric2.toml holds at 20 particles):
    /// water ρ 1000, ν 1e-6, g 9.81; no-slip dummy walls, the box a solid; the gauges H1–H4
    /// (by position) and P1–P8.
    pub fn case(&self) -> Case3d {
        let wall = Side::NoSlip;
        let mut probes: Vec<Probe3dSpec> = HEIGHTS
            .iter()
            .map(|&(name, x)| Probe3dSpec {
                name: name.into(),
                at: None,
                patch: None,
                height: Some([x, 0.5]),
            })
            .collect();
        probes.extend(Self::sensors().into_iter().map(|(name, at)| Probe3dSpec {
            name,
            at: Some(at),
            patch: None,
            height: None,
        }));
        Case3d {
            name: "spheric2".into(),
            description: format!(
                "SPHERIC test 2: 3D dam break against a box, {} particles over the column",
                self.per_column
            ),
            domain: Domain3dSpec {
                x: [0.0, TANK[0]],
                y: [0.0, TANK[1]],
                z: [0.0, TANK[2]],
                x_min: wall,
                x_max: wall,
                y_min: wall,
                y_max: wall,
                z_min: wall,
                z_max: Side::Open,
            },
            fluid: Fluid3dSpec {
                rho0: 1000.0,
                c0: self.c0,
                nu: 1e-6,
                gravity: [0.0, 0.0, -9.81],
            },
            particles: Particles3dSpec {
                dx: self.dx(),
                h_over_dx: self.h_over_dx,
            },
            regions: vec![Region3dSpec::cuboid(COLUMN_X, [0.0, TANK[1]], [0.0, DEPTH])],
            solids: vec![Solid3dSpec::cuboid(
                "box",
                wall,
                [BOX_LO[0], BOX_HI[0]],
                [BOX_LO[1], BOX_HI[1]],
                [BOX_LO[2], BOX_HI[2]],
            )],
            time: Time3dSpec {
                t_end: 6.0,
                energy_interval: 0.01,
                snapshot_interval: 0.1,
                gauge_interval: Some(0.001),
                courant_acoustic: 1.0,
            },
            delta_sph: (self.delta > 0.0).then_some(Delta3dSpec { delta: self.delta }),
            tank: None,
            packing: None,
            probes,
        }
    }

    /// The run's setup: the scheme, the column at rest (compressible hydrostatic density, masses
    /// ρ times the lattice cell) and the gauges, built as a case file is.
    pub fn setup(&self) -> Setup3d {
        self.case()
            .build()
            .expect("SPHERIC test 2's case is valid for any positive parameters")
    }

    /// [`Spheric2::setup`]'s scheme and particles.
    pub fn build(&self) -> (SchemeNd<3>, State<3>) {
        let s = self.setup();
        (s.scheme, s.state)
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
        assert_eq!(w.solids.len(), 1);
        assert_eq!(w.solid_at([0.75, 0.5, 0.1]), Some(0));
        assert!(st.pos.iter().all(|&p| w.solid_at(p).is_none()));
        assert_eq!(Spheric2::sensors().len(), 8);
    }
}
