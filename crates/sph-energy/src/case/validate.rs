//! Validation of a case: every field checked for physical meaning before anything runs, each
//! error naming the field, its value and the allowed range.

use super::WallModelKind;
use super::formula::{is_reserved, reserved_names};
use super::lattice::{Shape, lattice_count};
use super::{Case, CaseError, MAX_PARTICLES, MAX_STEPS, invalid};
use crate::boundary::dummy::DummyWalls;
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
        let p = &self.particles;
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
            let tol = 1e-9 * (range[1] - range[0]);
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
            }
        }
        Ok(())
    }

    /// `[tank]` against the rest of the case, and `[delta_sph]`.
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
        let tank = self.tank.as_ref().map(super::TankSpec::build).transpose()?;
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

impl Case {
    /// The wall model and the solids: names, polygons, thickness.
    fn validate_geometry(&self) -> Result<(), CaseError> {
        let dummy = self.walls.as_ref().map(|w| w.model) == Some(WallModelKind::Dummy);
        if let Some(l) = self.walls.as_ref().and_then(|w| w.layers) {
            let need = DummyWalls::layers_for(2.0 * self.h(), self.particles.dx);
            if !(1..=64).contains(&l) {
                return Err(invalid("walls.layers", l, "must lie in [1, 64]"));
            }
            if l < need {
                return Err(invalid(
                    "walls.layers",
                    l,
                    format!(
                        "{l} layers are thinner than the kernel support 2h = {:.4} ({need} layers \
                         of Δx): the wall would not fill a particle's support",
                        2.0 * self.h()
                    ),
                ));
            }
        }
        let d = &self.domain;
        for (k, pl) in self.plates.iter().enumerate() {
            let field = format!("plates[{k}]");
            if !dummy {
                return Err(invalid(
                    &format!("{field}.name"),
                    &pl.name,
                    "plates need walls.model = \"dummy\" (the mirrored ghosts model only the \
                     box's flat walls)",
                ));
            }
            if pl.name.trim().is_empty()
                || pl.name.chars().any(|c| c.is_control() || c == '"')
                || self.plates[..k].iter().any(|o| o.name == pl.name)
            {
                return Err(invalid(
                    &format!("{field}.name"),
                    format!("{:?}", pl.name),
                    "must be a non-empty name without quotes, used once",
                ));
            }
            if !pl.wall.is_wall() {
                return Err(invalid(
                    &format!("{field}.wall"),
                    format!("{:?}", pl.wall),
                    "must be \"no-slip\" or \"free-slip\"",
                ));
            }
            for (key, q) in [("from", pl.from), ("to", pl.to)] {
                let tol = 1e-9 * (d.x[1] - d.x[0]).max(d.z[1] - d.z[0]);
                let inside = q.iter().all(|v| v.is_finite())
                    && q[0] >= d.x[0] - tol
                    && q[0] <= d.x[1] + tol
                    && q[1] >= d.z[0] - tol
                    && q[1] <= d.z[1] + tol;
                if !inside {
                    return Err(invalid(
                        &format!("{field}.{key}"),
                        format!("[{}, {}]", q[0], q[1]),
                        format!(
                            "must be a point of the domain x ∈ [{}, {}], z ∈ [{}, {}]",
                            d.x[0], d.x[1], d.z[0], d.z[1]
                        ),
                    ));
                }
            }
            let len = (pl.to[0] - pl.from[0]).hypot(pl.to[1] - pl.from[1]);
            if len < self.particles.dx {
                return Err(invalid(
                    &format!("{field}.to"),
                    format!("[{}, {}]", pl.to[0], pl.to[1]),
                    format!(
                        "makes a plate {len:.3e} long, shorter than the spacing Δx = {}",
                        self.particles.dx
                    ),
                ));
            }
            // a free end under water: the fluid passing round it sees the plate's wall particles
            // appear and vanish at the end of its strip, and still water then stirs (measured:
            // 100 times the kinetic energy of the same tank without the plate, and sinking,
            // within 3 √(L/g)); until the end is modelled, a plate runs from wall to wall or
            // out of the water
            let regions = self.fluid_regions()?;
            let rests = |q: [f64; 2]| {
                let near = 0.5 * self.particles.dx;
                (q[0] - d.x[0] < near && d.x_min.is_wall())
                    || (d.x[1] - q[0] < near && d.x_max.is_wall())
                    || (q[1] - d.z[0] < near && d.z_min.is_wall())
                    || (d.z[1] - q[1] < near && d.z_max.is_wall())
                    || self.solids.iter().any(|s| {
                        crate::domain::geometry::Polygon::new(&s.polygon)
                            .is_ok_and(|p| p.contains(q) || p.distance(q) < near)
                    })
            };
            for (key, q) in [("from", pl.from), ("to", pl.to)] {
                if !rests(q)
                    && let Some(r) = regions
                        .iter()
                        .find(|r| r.holds(q, -0.5 * self.particles.dx))
                {
                    return Err(invalid(
                        &format!("{field}.{key}"),
                        format!("[{}, {}]", q[0], q[1]),
                        format!(
                            "is a free end of plate `{}` inside the fluid of {}: a plate's end \
                             under water is not modelled (the flow round it is stirred by the \
                             plate's wall particles appearing at its end); let the plate run \
                             from a wall or solid to another, or out of the water",
                            pl.name, r.field
                        ),
                    ));
                }
            }
            if d.x_min == Side::Periodic || d.z_min == Side::Periodic {
                return Err(invalid(
                    &field,
                    format!("(plate `{}`)", pl.name),
                    "plates need a box without periodic sides (a pair across a periodic seam is \
                     not tested against them)",
                ));
            }
        }
        let support = 2.0 * self.h();
        let polys = self.solid_polygons()?;
        for (k, (s, (name, poly))) in self.solids.iter().zip(&polys).enumerate() {
            let field = format!("solids[{k}]");
            if !dummy {
                return Err(invalid(
                    &format!("{field}.name"),
                    name,
                    "solids need walls.model = \"dummy\" (the mirrored ghosts model only the \
                     box's flat walls)",
                ));
            }
            if name.trim().is_empty() || name.chars().any(|c| c.is_control() || c == '"') {
                return Err(invalid(
                    &format!("{field}.name"),
                    format!("{name:?}"),
                    "must be a non-empty name without quotes",
                ));
            }
            if self.solids[..k].iter().any(|o| o.name == *name) {
                return Err(invalid(&format!("{field}.name"), name, "is used twice"));
            }
            if !s.wall.is_wall() {
                return Err(invalid(
                    &format!("{field}.wall"),
                    format!("{:?}", s.wall),
                    "must be \"no-slip\" or \"free-slip\"",
                ));
            }
            // thinner than the kernel support: fluid on both sides would feel each other through
            // it, and a particle pushed in could come out on the other side
            for e in 0..poly.edges() {
                let (a, b) = poly.edge(e);
                let n = poly.outward_normal(e);
                let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
                let len = (b[0] - a[0]).hypot(b[1] - a[1]);
                if len < 2.0 * support {
                    continue;
                }
                let probe = [mid[0] - support * n[0], mid[1] - support * n[1]];
                if !poly.contains(probe) {
                    return Err(invalid(
                        &format!("{field}.polygon"),
                        format!("(solid `{name}`)"),
                        format!(
                            "is thinner than the kernel support 2h = {support:.4} behind its edge \
                             {e} at ({:.4}, {:.4}): make it at least 2h thick",
                            mid[0], mid[1]
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Sampling points of a segment gauge per Δx of its length.
pub const SEGMENT_SAMPLES_PER_DX: f64 = 4.0;

/// The most sampling points one segment gauge may have: each is a kernel sum at every energy
/// row, so a gauge of 2 500 Δx costs about as much as 10⁵ particles' diagnostics.
pub const MAX_SEGMENT_POINTS: usize = 10_000;

impl Case {
    /// The gauges: plain unique names, one shape each, inside the domain and not inside a solid.
    fn validate_probes(&self) -> Result<(), CaseError> {
        let d = &self.domain;
        let polys = self.solid_polygons()?;
        let tol = 1e-9 * (d.x[1] - d.x[0]).max(d.z[1] - d.z[0]);
        let check_point = |field: &str, q: [f64; 2]| -> Result<(), CaseError> {
            let shown = format!("[{}, {}]", q[0], q[1]);
            if !(q[0].is_finite() && q[1].is_finite()) {
                return Err(invalid(field, shown, "must be finite"));
            }
            if q[0] < d.x[0] - tol
                || q[0] > d.x[1] + tol
                || q[1] < d.z[0] - tol
                || q[1] > d.z[1] + tol
            {
                return Err(invalid(
                    field,
                    shown,
                    format!(
                        "lies outside the domain x ∈ [{}, {}], z ∈ [{}, {}] (a gauge on a wall \
                         lies on its surface)",
                        d.x[0], d.x[1], d.z[0], d.z[1]
                    ),
                ));
            }
            for (name, poly) in &polys {
                if poly.contains(q) && poly.distance(q) > tol {
                    return Err(invalid(
                        field,
                        shown,
                        format!("lies inside solid `{name}` (a gauge on it lies on its surface)"),
                    ));
                }
            }
            Ok(())
        };
        for (k, p) in self.probes.iter().enumerate() {
            let field = format!("probes[{k}]");
            let plain = !p.name.is_empty()
                && p.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !plain {
                return Err(invalid(
                    &format!("{field}.name"),
                    format!("{:?}", p.name),
                    "must be a non-empty name of letters, digits, `_` and `-` (it names columns \
                     of probes.csv)",
                ));
            }
            if self.probes[..k].iter().any(|o| o.name == p.name) {
                return Err(invalid(&format!("{field}.name"), &p.name, "is used twice"));
            }
            match (p.at, p.segment) {
                (Some(q), None) => check_point(&format!("{field}.at"), q)?,
                (None, Some([a, b])) => {
                    check_point(&format!("{field}.segment"), a)?;
                    check_point(&format!("{field}.segment"), b)?;
                    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
                    if len <= tol {
                        return Err(invalid(
                            &format!("{field}.segment"),
                            format!("{:?}", [a, b]),
                            "has zero length (use `at` for a point gauge)",
                        ));
                    }
                    if let Some((name, _)) = polys.iter().find(|(_, s)| s.crossed_by(a, b, tol)) {
                        return Err(invalid(
                            &format!("{field}.segment"),
                            format!("{:?}", [a, b]),
                            format!(
                                "passes through solid `{name}` (a gauge reads the fluid: split \
                                 it into segments on the solid's surface)"
                            ),
                        ));
                    }
                    let points = (len / (self.particles.dx / SEGMENT_SAMPLES_PER_DX)).ceil();
                    if points > MAX_SEGMENT_POINTS as f64 {
                        return Err(invalid(
                            &format!("{field}.segment"),
                            format!("{:?}", [a, b]),
                            format!(
                                "is {:.0} Δx long: {points:.0} sampling points, more than the \
                                 {MAX_SEGMENT_POINTS} a gauge may have (a transducer is a few Δx \
                                 wide; split a long wall into several gauges)",
                                len / self.particles.dx
                            ),
                        ));
                    }
                }
                _ => {
                    return Err(invalid(
                        &field,
                        format!("(gauge `{}`)", p.name),
                        "needs either `at = [x, z]` (a point) or `segment = [[x0, z0], [x1, z1]]` \
                         (a wall segment), not both",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The gauges of `[[probes]]`; a segment is sampled no coarser than Δx/4.
    pub fn probes(&self) -> Vec<crate::diagnostics::probes::Probe> {
        use crate::diagnostics::probes::Probe;
        let spacing = self.particles.dx / SEGMENT_SAMPLES_PER_DX;
        self.probes
            .iter()
            .map(|p| match (p.at, p.segment) {
                (Some(q), _) => Probe::point(&p.name, q),
                (None, Some([a, b])) => Probe::segment(&p.name, a, b, spacing),
                (None, None) => unreachable!("validated: a gauge has a shape"),
            })
            .collect()
    }
}
