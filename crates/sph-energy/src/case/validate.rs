//! Validation of a case: every field checked for physical meaning before anything runs, each
//! error naming the field, its value and the allowed range.

use super::formula::{is_reserved, reserved_names};
use super::lattice::lattice_count;
use super::{Case, CaseError, MAX_PARTICLES, MAX_STEPS, invalid};
use crate::boundary::Side;

const MAX_ROWS: f64 = 1e7;
const MAX_SNAPSHOTS: f64 = 1e5;

impl Case {
    /// Check every field for physical meaning.
    pub fn validate(&self) -> Result<(), CaseError> {
        let pos = |field: &str, v: f64| -> Result<(), CaseError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(field, v, "must be a positive finite number"))
            }
        };
        if self.name.trim().is_empty()
            || self.name == "."
            || self.name == ".."
            || self
                .name
                .chars()
                .any(|c| c == '/' || c == '\\' || c.is_control())
        {
            return Err(invalid(
                "name",
                format!("{:?}", self.name),
                "must be a plain file name (not empty, `.` or `..`, no path separators)",
            ));
        }
        let f = &self.fluid;
        pos("fluid.rho0", f.rho0)?;
        pos("fluid.c0", f.c0)?;
        if !(f.nu.is_finite() && f.nu >= 0.0) {
            return Err(invalid("fluid.nu", f.nu, "must be ≥ 0 and finite"));
        }
        if !(f.gravity[0].is_finite() && f.gravity[1].is_finite()) {
            return Err(invalid(
                "fluid.gravity",
                format!("{:?}", f.gravity),
                "must be finite",
            ));
        }
        let p = &self.particles;
        pos("particles.dx", p.dx)?;
        if !(p.h_over_dx.is_finite() && (1.0..=5.0).contains(&p.h_over_dx)) {
            return Err(invalid(
                "particles.h_over_dx",
                p.h_over_dx,
                "must lie in [1, 5] (the paper uses 2.8)",
            ));
        }
        let d = &self.domain;
        for (axis, name, range, sides) in [
            (0, "x", d.x, [d.x_min, d.x_max]),
            (1, "z", d.z, [d.z_min, d.z_max]),
        ] {
            if !(range[0].is_finite() && range[1].is_finite() && range[0] < range[1]) {
                return Err(invalid(
                    &format!("domain.{name}"),
                    format!("{range:?}"),
                    "must be [min, max] with min < max",
                ));
            }
            if (sides[0] == Side::Periodic) != (sides[1] == Side::Periodic) {
                return Err(invalid(
                    &format!("domain.{name}_min/{name}_max"),
                    format!("{:?}/{:?}", sides[0], sides[1]),
                    "a periodic axis must be periodic on both sides",
                ));
            }
            let block = if axis == 0 { p.block_x } else { p.block_z };
            let bfield = if axis == 0 {
                "particles.block_x"
            } else {
                "particles.block_z"
            };
            lattice_count(bfield, block, p.dx)?;
            let tol = 1e-9 * (range[1] - range[0]);
            if sides[0] == Side::Periodic {
                if (block[0] - range[0]).abs() > tol || (block[1] - range[1]).abs() > tol {
                    return Err(invalid(
                        bfield,
                        format!("{block:?}"),
                        format!(
                            "along the periodic axis {name} the block must fill domain.{name} = {range:?}"
                        ),
                    ));
                }
                if range[1] - range[0] < 3.0 * 2.0 * self.h() {
                    return Err(invalid(
                        &format!("domain.{name}"),
                        format!("{range:?}"),
                        format!(
                            "a periodic length must be at least 3 kernel supports (3 × 2h = {})",
                            6.0 * self.h()
                        ),
                    ));
                }
            }
            if sides[0].is_wall() && block[0] < range[0] - tol {
                return Err(invalid(
                    bfield,
                    format!("{block:?}"),
                    format!("the fluid block crosses the wall at {name} = {}", range[0]),
                ));
            }
            if sides[1].is_wall() && block[1] > range[1] + tol {
                return Err(invalid(
                    bfield,
                    format!("{block:?}"),
                    format!("the fluid block crosses the wall at {name} = {}", range[1]),
                ));
            }
            if block[0] < range[0] - tol || block[1] > range[1] + tol {
                return Err(invalid(
                    bfield,
                    format!("{block:?}"),
                    format!("the fluid block lies outside the box domain.{name} = {range:?}"),
                ));
            }
        }
        let t = &self.time;
        pos("time.t_end", t.t_end)?;
        pos("time.energy_interval", t.energy_interval)?;
        if !(t.snapshot_interval.is_finite() && t.snapshot_interval >= 0.0) {
            return Err(invalid(
                "time.snapshot_interval",
                t.snapshot_interval,
                "must be ≥ 0 (0: first and last only)",
            ));
        }
        for (field, v, max) in [
            ("time.courant_acoustic", t.courant_acoustic, 2.4),
            ("time.courant_viscous", t.courant_viscous, 0.16),
            ("time.courant_force", t.courant_force, 1.0),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= max) {
                return Err(invalid(
                    field,
                    v,
                    format!("must lie in (0, {max}] (RK4 stability limit, docs/theory.md §4.3)"),
                ));
            }
        }
        let n = self.particle_count();
        if n > MAX_PARTICLES {
            return Err(invalid(
                "particles.dx",
                p.dx,
                format!(
                    "gives {n} particles, above the limit of {MAX_PARTICLES} (about 1 KB each)"
                ),
            ));
        }
        // time-step floor: the rule of docs/theory.md §4.3 without the velocity and force limits is an
        // upper bound of Δt; refuse cases that would need more than MAX_STEPS steps.
        let h = self.h();
        let mut dt_bound = t.courant_acoustic * h / f.c0;
        let mut limit = "acoustic limit C_a h/c0";
        if f.nu > 0.0 && t.courant_viscous * h * h / f.nu < dt_bound {
            dt_bound = t.courant_viscous * h * h / f.nu;
            limit = "viscous limit C_ν h²/ν";
        }
        if t.t_end / dt_bound > MAX_STEPS {
            return Err(invalid(
                "time.t_end",
                t.t_end,
                format!(
                    "needs more than {MAX_STEPS:e} steps: the time step is at most {dt_bound:.3e} \
                     ({limit}), below the floor t_end/{MAX_STEPS:e}"
                ),
            ));
        }
        if t.t_end / t.energy_interval > MAX_ROWS {
            return Err(invalid(
                "time.energy_interval",
                t.energy_interval,
                format!(
                    "gives more than {MAX_ROWS:e} energy rows to t_end = {}",
                    t.t_end
                ),
            ));
        }
        if t.snapshot_interval > 0.0 && t.t_end / t.snapshot_interval > MAX_SNAPSHOTS {
            return Err(invalid(
                "time.snapshot_interval",
                t.snapshot_interval,
                format!(
                    "gives more than {MAX_SNAPSHOTS:e} snapshots to t_end = {}",
                    t.t_end
                ),
            ));
        }
        let hl = &self.health;
        if !(hl.max_mach.is_finite() && hl.max_mach > 0.0) {
            return Err(invalid(
                "health.max_mach",
                hl.max_mach,
                "must be a positive number",
            ));
        }
        if !(hl.max_density_deviation.is_finite() && hl.max_density_deviation > 0.0) {
            return Err(invalid(
                "health.max_density_deviation",
                hl.max_density_deviation,
                "must be a positive number",
            ));
        }
        for name in self.initial.constants.keys() {
            if is_reserved(name) {
                return Err(invalid(
                    &format!("initial.constants.{name}"),
                    name,
                    format!("is a reserved name ({})", reserved_names()),
                ));
            }
        }
        Ok(())
    }
}
