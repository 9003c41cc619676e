//! Validation of a case: every field checked for physical meaning before anything runs, each
//! error naming the field, its value and the allowed range.

use super::formula::{is_reserved, reserved_names};
use super::lattice::{Shape, lattice_count};
use super::{Case, CaseError, MAX_PARTICLES, MAX_STEPS, invalid};
use crate::domain::Side;

const MAX_ROWS: f64 = 1e7;
const MAX_SNAPSHOTS: f64 = 1e5;

/// A positive finite number, or the error naming `field`.
fn positive(field: &str, v: f64) -> Result<(), CaseError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, v, "must be a positive finite number"))
    }
}

impl Case {
    /// Check every field for physical meaning.
    pub fn validate(&self) -> Result<(), CaseError> {
        self.validate_fluid()?;
        self.validate_domain()?;
        self.validate_geometry()?;
        self.validate_probes()?;
        self.validate_tank()?;
        self.validate_time()?;
        self.validate_health()
    }

    /// The name, `[fluid]` and `[particles]`.
    fn validate_fluid(&self) -> Result<(), CaseError> {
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
        positive("fluid.rho0", f.rho0)?;
        positive("fluid.c0", f.c0)?;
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
        if let Some(fc) = self.faces {
            positive("faces.gap", fc.gap)?;
            if !(fc.omega.is_finite() && fc.omega >= 0.0) {
                return Err(invalid("faces.omega", fc.omega, "must be ≥ 0 and finite"));
            }
        }
        let p = &self.particles;
        positive("particles.dx", p.dx)?;
        if !(p.h_over_dx.is_finite() && (1.0..=5.0).contains(&p.h_over_dx)) {
            return Err(invalid(
                "particles.h_over_dx",
                p.h_over_dx,
                "must lie in [1, 5] (the paper uses 2.8)",
            ));
        }
        Ok(())
    }

    /// `[domain]`: each axis's range and sides, and the fluid regions inside the box.
    fn validate_domain(&self) -> Result<(), CaseError> {
        let d = &self.domain;
        let regions = self.fluid_regions()?;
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
            if sides[0] == Side::Periodic && range[1] - range[0] < 3.0 * 2.0 * self.h() {
                return Err(invalid(
                    &format!("domain.{name}"),
                    format!("{range:?}"),
                    format!(
                        "a periodic length must be at least 3 kernel supports (3 × 2h = {})",
                        6.0 * self.h()
                    ),
                ));
            }
            for reg in &regions {
                self.check_region_on_axis(reg, axis, name, range, sides)?;
            }
        }
        Ok(())
    }

    /// A fluid region along one axis of the box: a whole number of spacings, inside the box,
    /// not across a wall, filling a periodic axis.
    fn check_region_on_axis(
        &self,
        reg: &super::lattice::Region<'_>,
        axis: usize,
        name: &str,
        range: [f64; 2],
        sides: [Side; 2],
    ) -> Result<(), CaseError> {
        let p = &self.particles;
        let tol = 1e-9 * (range[1] - range[0]);
        let (lo, hi) = reg.bounds();
        let block = [lo[axis], hi[axis]];
        let bfield = match reg.shape {
            Shape::Rect { .. } if reg.field == "particles.block" => {
                format!("particles.block_{name}")
            }
            Shape::Rect { .. } => format!("{}.{name}", reg.field),
            Shape::Poly(_) => format!("{}.polygon", reg.field),
        };
        if let Shape::Rect { .. } = reg.shape {
            lattice_count(&bfield, block, p.dx)?;
        }
        if sides[0] == Side::Periodic
            && reg.field == "particles.block"
            && ((block[0] - range[0]).abs() > tol || (block[1] - range[1]).abs() > tol)
        {
            return Err(invalid(
                &bfield,
                format!("{block:?}"),
                format!(
                    "along the periodic axis {name} the block must fill domain.{name} = {range:?}"
                ),
            ));
        }
        if sides[0].is_wall() && block[0] < range[0] - tol {
            return Err(invalid(
                &bfield,
                format!("{block:?}"),
                format!("the fluid block crosses the wall at {name} = {}", range[0]),
            ));
        }
        if sides[1].is_wall() && block[1] > range[1] + tol {
            return Err(invalid(
                &bfield,
                format!("{block:?}"),
                format!("the fluid block crosses the wall at {name} = {}", range[1]),
            ));
        }
        if block[0] < range[0] - tol || block[1] > range[1] + tol {
            return Err(invalid(
                &bfield,
                format!("{block:?}"),
                format!("the fluid block lies outside the box domain.{name} = {range:?}"),
            ));
        }
        Ok(())
    }

    /// `[tank]` against the rest of the case, `[delta_sph]` and `[les]`.
    fn validate_tank(&self) -> Result<(), CaseError> {
        if let Some(tank) = &self.tank {
            let d = &self.domain;
            let periodic = [d.x_min, d.x_max, d.z_min, d.z_max].contains(&Side::Periodic);
            tank.validate(self.time.t_end, periodic)?;
        }
        if let Some(d) = self.delta_sph
            && !(d.delta.is_finite() && d.delta > 0.0 && d.delta <= 1.0)
        {
            return Err(invalid(
                "delta_sph.delta",
                d.delta,
                "must lie in (0, 1] (0.1 is the usual value)",
            ));
        }
        if let Some(l) = self.les {
            if self.delta_sph.is_some() {
                return Err(invalid(
                    "les",
                    "[les] with [delta_sph]",
                    "the δ-LES-SPH closure sets the density diffusion itself, from the strain \
                     rate: remove the [delta_sph] table",
                ));
            }
            for (field, v, hint) in [
                ("les.c_s", l.c_s, "0.12 is the closure's value"),
                ("les.c_delta", l.c_delta, "1.5 is the closure's value"),
                ("les.filter", l.filter, "l/h; 2 is the kernel's radius"),
            ] {
                if !(v.is_finite() && v > 0.0 && v <= 10.0) {
                    return Err(invalid(field, v, format!("must lie in (0, 10] ({hint})")));
                }
            }
            if !(l.cap.is_finite() && l.cap > 0.0 && l.cap <= 1.0) {
                return Err(invalid(
                    "les.cap",
                    l.cap,
                    "must lie in (0, 1] (0.2 is the closure's value)",
                ));
            }
        }
        Ok(())
    }

    /// `[time]`, and the size of the run it asks for: particles, steps, rows and snapshots.
    fn validate_time(&self) -> Result<(), CaseError> {
        let (p, f) = (&self.particles, &self.fluid);
        let t = &self.time;
        positive("time.t_end", t.t_end)?;
        positive("time.energy_interval", t.energy_interval)?;
        if !(t.snapshot_interval.is_finite() && t.snapshot_interval >= 0.0) {
            return Err(invalid(
                "time.snapshot_interval",
                t.snapshot_interval,
                "must be ≥ 0 (0: first and last only)",
            ));
        }
        if let Some(pi) = t.probe_interval {
            if !(pi.is_finite() && pi >= 0.0) {
                return Err(invalid(
                    "time.probe_interval",
                    pi,
                    "must be ≥ 0 (0: every step)",
                ));
            }
            if self.probes.is_empty() {
                return Err(invalid(
                    "time.probe_interval",
                    pi,
                    "is given, but the case has no [[probes]] to read",
                ));
            }
            if pi > 0.0 && t.t_end / pi > MAX_ROWS {
                return Err(invalid(
                    "time.probe_interval",
                    pi,
                    format!(
                        "gives more than {MAX_ROWS:e} gauge rows to t_end = {}",
                        t.t_end
                    ),
                ));
            }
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
        let g = f.gravity[0].hypot(f.gravity[1]);
        let tank = self.tank.as_ref().map(|t| t.build(g)).transpose()?;
        let (dt_bound, limit) = self
            .time_step_control(tank.as_ref())
            .longest(self.h(), f.c0, f.nu);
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
        Ok(())
    }

    /// `[packing]`: a settling needs gravity, and positive times and limits.
    fn validate_packing(&self, pk: &super::PackingSpec) -> Result<(), CaseError> {
        let g = self.fluid.gravity;
        if g[0] == 0.0 && g[1] == 0.0 {
            return Err(invalid(
                "packing",
                "[packing]",
                "settles the particles under gravity: fluid.gravity is zero (a flow without \
                 gravity starts from its lattice)",
            ));
        }
        for (field, v) in [
            ("packing.damping_time", pk.damping_time),
            ("packing.max_time", pk.max_time),
            ("packing.tolerance", Some(pk.tolerance)),
            ("packing.max_displacement", Some(pk.max_displacement)),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v > 0.0)
            {
                return Err(invalid(field, v, "must be a positive number"));
            }
        }
        Ok(())
    }

    /// `[health]` and the names of `[initial.constants]`.
    fn validate_health(&self) -> Result<(), CaseError> {
        let hl = &self.health;
        if !(hl.max_mach.is_finite() && hl.max_mach > 0.0) {
            return Err(invalid(
                "health.max_mach",
                hl.max_mach,
                "must be a positive number",
            ));
        }
        for (field, v) in [
            ("health.max_density_deviation", hl.max_density_deviation),
            ("health.max_energy_gain", hl.max_energy_gain),
            ("health.max_residual", hl.max_residual),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(field, v, "must be a positive number"));
            }
        }
        if let Some(pk) = &self.packing {
            self.validate_packing(pk)?;
        }
        if !(hl.max_numerical_share > 0.0 && hl.max_numerical_share <= 1.0) {
            return Err(invalid(
                "health.max_numerical_share",
                hl.max_numerical_share,
                "must be a share in (0, 1]",
            ));
        }
        if hl.on_numerical == super::Action::Stop {
            return Err(invalid(
                "health.on_numerical",
                "stop",
                "the numerical share is checked once, at the end of the run: \"warn\" or \"ignore\"",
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
