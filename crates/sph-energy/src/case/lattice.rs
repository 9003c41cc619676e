//! The lattice builder: fluid particles at the cell centres of a square lattice filling the
//! case's block, rows from the top down, with the initial fields evaluated there, and the
//! validated [`Setup`] (scheme and initial state) built from them.

use super::formula::Formula;
use super::{Case, CaseError, Setup, invalid};
use crate::boundary::Side;
use crate::integrator::TimeStepControl;
use crate::kernel::WendlandC2;
use crate::particles::{Accumulators, State, Vec2};
use crate::scheme::{Physics, Scheme};
use std::collections::BTreeMap;

/// Number of lattice cells of size `dx` in `range`, which must be a whole number.
pub(super) fn lattice_count(field: &str, range: [f64; 2], dx: f64) -> Result<usize, CaseError> {
    let len = range[1] - range[0];
    if !(len.is_finite() && len > 0.0) {
        return Err(invalid(
            field,
            format!("{range:?}"),
            "must be [min, max] with min < max",
        ));
    }
    let n = (len / dx).round();
    if n < 1.0 || ((n * dx - len).abs() > 1e-9 * len) {
        return Err(invalid(
            field,
            format!("{range:?}"),
            format!("length {len} is not a whole number of particles.dx = {dx}"),
        ));
    }
    Ok(n as usize)
}

impl Case {
    /// Values of the built-in names and constants available to formulas.
    fn formula_names(&self) -> BTreeMap<String, f64> {
        let f = &self.fluid;
        let mut m = self.initial.constants.clone();
        let g = (f.gravity[0] * f.gravity[0] + f.gravity[1] * f.gravity[1]).sqrt();
        for (k, v) in [
            ("rho0", f.rho0),
            ("c0", f.c0),
            ("nu", f.nu),
            ("mu", f.rho0 * f.nu),
            ("g", g),
            ("dx", self.particles.dx),
            ("h", self.h()),
        ] {
            m.insert(k.to_string(), v);
        }
        m
    }

    /// Compile the initial-field formulas and call `f(x, z, u, w, p)` at every lattice point (rows
    /// from the top down, so that ids run along the surface first); then check the sound speed
    /// against the paper's 1 % density rule with the initial velocities.
    pub(super) fn particle_fields(
        &self,
        mut f: impl FnMut(f64, f64, f64, f64, f64),
    ) -> Result<(), CaseError> {
        let fl = &self.fluid;
        let p = &self.particles;
        let names = self.formula_names();
        let fu = Formula::compile("initial.u", &self.initial.u, &names)?;
        let fw = Formula::compile("initial.w", &self.initial.w, &names)?;
        let fp = Formula::compile("initial.p", &self.initial.p, &names)?;
        let nx = lattice_count("particles.block_x", p.block_x, p.dx)?;
        let nz = lattice_count("particles.block_z", p.block_z, p.dx)?;
        let mut vars = Vec::new();
        let mut u_max = 0.0f64;
        for j in 0..nz {
            let z = p.block_z[1] - (j as f64 + 0.5) * p.dx;
            for i in 0..nx {
                let x = p.block_x[0] + (i as f64 + 0.5) * p.dx;
                let u = fu.eval(x, z, &mut vars)?;
                let w = fw.eval(x, z, &mut vars)?;
                let pr = fp.eval(x, z, &mut vars)?;
                // ρ = ρ0 + p/c0²   (paper II.2)
                let r = fl.rho0 + pr / (fl.c0 * fl.c0);
                if r <= 0.0 {
                    return Err(CaseError::FormulaValue {
                        field: "initial.p".into(),
                        formula: super::formula::echo(&self.initial.p),
                        x,
                        z,
                        value: format!("p = {pr}, a non-positive density {r}"),
                    });
                }
                u_max = u_max.max((u * u + w * w).sqrt());
                f(x, z, u, w, pr);
            }
        }
        if self.health.check_sound_speed {
            // c0 ≥ 10 max(U_max, √(Δp_max/ρ0))   (docs/theory.md §4.1: density variation below 1 % of
            // ρ0, paper §IV), Δp_max = ρ0 |g_a| × the fluid height along each non-periodic axis a.
            let d = &self.domain;
            let height = [
                if d.x_min == Side::Periodic {
                    0.0
                } else {
                    p.block_x[1] - p.block_x[0]
                },
                if d.z_min == Side::Periodic {
                    0.0
                } else {
                    p.block_z[1] - p.block_z[0]
                },
            ];
            let dp = fl.rho0 * (fl.gravity[0].abs() * height[0] + fl.gravity[1].abs() * height[1]);
            let u_static = (dp / fl.rho0).sqrt();
            let c_min = 10.0 * u_max.max(u_static);
            if fl.c0 < c_min * (1.0 - 1e-9) {
                return Err(invalid(
                    "fluid.c0",
                    fl.c0,
                    format!(
                        "too small for the 1 % density rule (docs/theory.md §4.1): c0 must be at least \
                         10 max(U_max, √(Δp_max/ρ0)) = {c_min:.6} (U_max = {u_max:.6} from the \
                         initial velocity, √(Δp_max/ρ0) = {u_static:.6} from gravity over the fluid \
                         height); set `health.check_sound_speed = false` to run anyway"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Validate and build the scheme and the initial particles.
    pub fn build(&self) -> Result<Setup, CaseError> {
        self.validate()?;
        let f = &self.fluid;
        let p = &self.particles;
        let n = self.particle_count();
        let mut pos: Vec<Vec2> = Vec::with_capacity(n);
        let mut vel: Vec<Vec2> = Vec::with_capacity(n);
        let mut rho = Vec::with_capacity(n);
        let mut mass = Vec::with_capacity(n);
        let vol = p.dx * p.dx;
        self.particle_fields(|x, z, u, w, pr| {
            // ρ = ρ0 + p/c0² (paper II.2); m = ρ Δx² (docs/theory.md §8)
            let r = f.rho0 + pr / (f.c0 * f.c0);
            pos.push([x, z]);
            vel.push([u, w]);
            rho.push(r);
            mass.push(r * vol);
        })?;
        let state = State {
            id: (0..n as u64).collect(),
            e: vec![0.0; n],
            pos,
            vel,
            rho,
            mass,
            t: 0.0,
            acc: Accumulators::default(),
        };
        let physics = Physics {
            rho0: f.rho0,
            c0: f.c0,
            mu: f.rho0 * f.nu,
            gravity: f.gravity,
        };
        let scheme = Scheme::new(WendlandC2::new(self.h(), 2), physics, self.domain());
        let t = &self.time;
        Ok(Setup {
            scheme,
            state,
            control: TimeStepControl {
                courant_acoustic: t.courant_acoustic,
                courant_viscous: t.courant_viscous,
                courant_force: t.courant_force,
            },
        })
    }

    /// Number of fluid particles of the lattice (0 if the block is malformed).
    pub fn particle_count(&self) -> usize {
        let p = &self.particles;
        match (
            lattice_count("particles.block_x", p.block_x, p.dx),
            lattice_count("particles.block_z", p.block_z, p.dx),
        ) {
            (Ok(nx), Ok(nz)) => nx.saturating_mul(nz),
            _ => 0,
        }
    }
}
