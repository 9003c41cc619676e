//! The lattice of the fluid: particles at the cell centres of a square lattice filling the
//! case's regions, rows from the top down, with the initial fields evaluated there.

use super::formula::Formula;
use super::{Case, CaseError, invalid};
use crate::domain::Side;
use crate::domain::geometry::Polygon;
use crate::particles::Vec2;
use std::collections::{BTreeMap, HashMap};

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

    /// The fluid regions: the `[particles]` block (if given) and the `[[regions]]`, each with
    /// the field name its errors carry and its initial-field formulas.
    pub(super) fn fluid_regions(&self) -> Result<Vec<Region<'_>>, CaseError> {
        let p = &self.particles;
        let ini = &self.initial;
        let mut out = Vec::new();
        match (p.block_x, p.block_z) {
            (Some(x), Some(z)) => out.push(Region {
                field: "particles.block".into(),
                shape: Shape::Rect { x, z },
                u: ("initial.u".into(), &ini.u),
                w: ("initial.w".into(), &ini.w),
                p: ("initial.p".into(), &ini.p),
            }),
            (None, None) => {}
            (Some(_), None) => {
                return Err(invalid(
                    "particles.block_z",
                    "missing",
                    "block_x is given: give block_z too",
                ));
            }
            (None, Some(_)) => {
                return Err(invalid(
                    "particles.block_x",
                    "missing",
                    "block_z is given: give block_x too",
                ));
            }
        }
        for (k, r) in self.regions.iter().enumerate() {
            let field = format!("regions[{k}]");
            let shape = match (&r.polygon, r.x, r.z) {
                (Some(poly), None, None) => Shape::Poly(
                    Polygon::new(poly)
                        .map_err(|e| {
                            invalid(
                                &format!("{field}.polygon"),
                                format!("{poly:?}"),
                                e.to_string(),
                            )
                        })?
                        .simplified(OUTLINE_TOLERANCE * p.dx),
                ),
                (None, Some(x), Some(z)) => Shape::Rect { x, z },
                _ => {
                    return Err(invalid(
                        &field,
                        "",
                        "give either a rectangle (x = [min, max] and z = [min, max]) or a polygon",
                    ));
                }
            };
            out.push(Region {
                shape,
                u: pick(&field, "u", &r.u, &ini.u),
                w: pick(&field, "w", &r.w, &ini.w),
                p: pick(&field, "p", &r.p, &ini.p),
                field,
            });
        }
        if out.is_empty() {
            return Err(invalid(
                "particles.block_x",
                "missing",
                "no fluid: give particles.block_x and block_z, or [[regions]]",
            ));
        }
        Ok(out)
    }

    /// Compile the initial-field formulas and call `f(x, z, u, w, p)` at every lattice point of
    /// every fluid region (rows from the top down, so that ids run along the surface first); a
    /// point inside a solid or on another region's point is refused; then check the sound speed
    /// against the paper's 1 % density rule with the initial velocities.
    pub(super) fn particle_fields(
        &self,
        mut f: impl FnMut(f64, f64, f64, f64, f64),
    ) -> Result<(), CaseError> {
        let fl = &self.fluid;
        let p = &self.particles;
        let names = self.formula_names();
        let regions = self.fluid_regions()?;
        let solids = self.solid_polygons()?;
        let d = &self.domain;
        let dom_lo = [d.x[0], d.z[0]];
        let mut vars = Vec::new();
        let mut u_max = 0.0f64;
        // region extents, for the hydrostatic pressure range of the sound-speed rule
        let (mut ext_lo, mut ext_hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        // earlier regions' points by lattice cell, to refuse overlaps (only with several)
        let mut taken: HashMap<(i64, i64), Vec<Vec2>> = HashMap::new();
        let several = regions.len() > 1;
        for reg in &regions {
            let fu = Formula::compile(&reg.u.0, reg.u.1, &names)?;
            let fw = Formula::compile(&reg.w.0, reg.w.1, &names)?;
            let fp = Formula::compile(&reg.p.0, reg.p.1, &names)?;
            let points = reg.points(p.dx, dom_lo)?;
            let (lo, hi) = reg.bounds();
            for a in 0..2 {
                ext_lo[a] = ext_lo[a].min(lo[a]);
                ext_hi[a] = ext_hi[a].max(hi[a]);
            }
            let mut mine: Vec<((i64, i64), Vec2)> = Vec::new();
            for [x, z] in points {
                self.check_point(&reg.field, [x, z], &solids)?;
                if several {
                    let key = ((x / p.dx).floor() as i64, (z / p.dx).floor() as i64);
                    for dk in -1..=1 {
                        for dl in -1..=1 {
                            let near = taken.get(&(key.0 + dk, key.1 + dl));
                            if let Some(q) = near
                                .into_iter()
                                .flatten()
                                .find(|q| (q[0] - x).hypot(q[1] - z) < 0.5 * p.dx)
                            {
                                return Err(invalid(
                                    &reg.field,
                                    format!("the fluid point {}", crate::text::point([x, z])),
                                    format!(
                                        "overlaps an earlier region's point ({:.6}, {:.6}): \
                                         fluid regions must not overlap",
                                        q[0], q[1]
                                    ),
                                ));
                            }
                        }
                    }
                    mine.push((key, [x, z]));
                }
                let u = fu.eval(x, z, &mut vars)?;
                let w = fw.eval(x, z, &mut vars)?;
                let pr = fp.eval(x, z, &mut vars)?;
                let r = crate::physics::density(fl.c0, fl.rho0, pr);
                if r <= 0.0 {
                    return Err(CaseError::FormulaValue {
                        field: reg.p.0.clone(),
                        formula: super::formula::echo(reg.p.1),
                        x,
                        z,
                        value: format!("p = {pr}, a non-positive density {r}"),
                    });
                }
                u_max = u_max.max((u * u + w * w).sqrt());
                f(x, z, u, w, pr);
            }
            for (key, q) in mine {
                taken.entry(key).or_default().push(q);
            }
        }
        if self.health.check_sound_speed {
            self.check_sound_speed(u_max, ext_lo, ext_hi)?;
        }
        Ok(())
    }

    /// The initial velocities of the case's formulas at `pos`, particle k being the lattice
    /// point `id[k]` of [`Case::build`] (its region's formulas): the fields of a packed start,
    /// set where the packing left the particles (docs/theory.md §4.4).
    pub fn velocities_at(&self, pos: &[Vec2], id: &[u64]) -> Result<Vec<Vec2>, CaseError> {
        let names = self.formula_names();
        let regions = self.fluid_regions()?;
        let d = &self.domain;
        let dom_lo = [d.x[0], d.z[0]];
        // the ids of region k end at ends[k] (the lattice order of `build`)
        let (mut ends, mut formulas, mut n) = (Vec::new(), Vec::new(), 0u64);
        for reg in &regions {
            n += reg.points(self.particles.dx, dom_lo)?.len() as u64;
            ends.push(n);
            formulas.push((
                Formula::compile(&reg.u.0, reg.u.1, &names)?,
                Formula::compile(&reg.w.0, reg.w.1, &names)?,
            ));
        }
        let mut vars = Vec::new();
        pos.iter()
            .zip(id)
            .map(|(&[x, z], &i)| {
                let k = ends.partition_point(|&e| e <= i).min(formulas.len() - 1);
                let (fu, fw) = &formulas[k];
                Ok([fu.eval(x, z, &mut vars)?, fw.eval(x, z, &mut vars)?])
            })
            .collect()
    }

    /// A fluid point of `field` at `[x, z]`: not inside a solid, nor within Δx/10 of one or of
    /// a plate.
    fn check_point(
        &self,
        field: &str,
        [x, z]: Vec2,
        solids: &[(&str, Polygon)],
    ) -> Result<(), CaseError> {
        let p = &self.particles;
        if let Some((name, _)) = solids.iter().find(|(_, s)| s.contains([x, z])) {
            return Err(invalid(
                field,
                format!("the fluid point {}", crate::text::point([x, z])),
                format!("lies inside solid `{name}`: fluid and solids must not overlap"),
            ));
        }
        // a block that overlaps a solid by less than one spacing puts particles on its
        // wall (0.001 from it: Mach 0.25 in the first step). A lattice along a slope
        // comes as near as 0.22 Δx and holds still (test), so the floor is Δx/10.
        let near = 0.1 * p.dx;
        if let Some((name, d)) = solids
            .iter()
            .filter(|(_, s)| {
                let (lo, hi) = s.bounds();
                x > lo[0] - near && x < hi[0] + near && z > lo[1] - near && z < hi[1] + near
            })
            .map(|(n, s)| (n, s.distance([x, z])))
            .find(|(_, d)| *d < near)
        {
            return Err(invalid(
                field,
                format!("the fluid point {}", crate::text::point([x, z])),
                format!(
                    "lies {d:.3e} from solid `{name}`, less than a tenth of a spacing \
                     (Δx/10 = {}): fluid and solids must not overlap",
                    0.1 * p.dx
                ),
            ));
        }
        if let Some(pl) = self
            .plates
            .iter()
            .find(|pl| crate::domain::geometry::Plate::new(pl.from, pl.to).distance([x, z]) < near)
        {
            return Err(invalid(
                field,
                format!("the fluid point {}", crate::text::point([x, z])),
                format!(
                    "lies less than a tenth of a spacing from plate `{}`: place plates \
                     between the lattice's rows or columns",
                    pl.name
                ),
            ));
        }
        Ok(())
    }

    /// The sound speed against the 1 % density rule, from the fastest initial velocity `u_max`
    /// and the fluid's extent [`lo`, `hi`].
    fn check_sound_speed(&self, u_max: f64, ext_lo: Vec2, ext_hi: Vec2) -> Result<(), CaseError> {
        let (fl, d) = (&self.fluid, &self.domain);
        // c0 ≥ 10 max(U_max, √(Δp_max/ρ0))   (docs/theory.md §4.1: density variation below 1 % of
        // ρ0, paper §IV), Δp_max = ρ0 |g_a| × the fluid height along each non-periodic axis a.
        let height = [
            if d.x_min == Side::Periodic {
                0.0
            } else {
                ext_hi[0] - ext_lo[0]
            },
            if d.z_min == Side::Periodic {
                0.0
            } else {
                ext_hi[1] - ext_lo[1]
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
        Ok(())
    }
}

/// How far (in Δx) a solid's or region's outline may move when the set-up drops the vertices of
/// a curve digitised finer than the lattice resolves ([`Polygon::simplified`]): well inside the
/// Δx/10 a fluid point must keep from a solid.
pub const OUTLINE_TOLERANCE: f64 = 0.05;

/// The (field, formula) of a region's initial field `name`: its own, else `[initial]`'s.
fn pick<'a>(field: &str, name: &str, own: &'a Option<String>, dflt: &'a str) -> (String, &'a str) {
    match own {
        Some(f) => (format!("{field}.{name}"), f.as_str()),
        None => (format!("initial.{name}"), dflt),
    }
}

/// The shape of a fluid region.
pub(super) enum Shape {
    /// [x0, x1] × [z0, z1], a whole number of Δx each way, lattice from its corner.
    Rect { x: [f64; 2], z: [f64; 2] },
    /// A polygon filled with the lattice of the box (x = x_min + (i + ½)Δx).
    Poly(Polygon),
}

/// A fluid region of a case: its field name, shape and (field, formula) of u, w and p.
pub(super) struct Region<'a> {
    pub(super) field: String,
    pub(super) shape: Shape,
    pub(super) u: (String, &'a str),
    pub(super) w: (String, &'a str),
    pub(super) p: (String, &'a str),
}

impl Region<'_> {
    /// The lattice points, rows from the top down.
    fn points(&self, dx: f64, dom_lo: Vec2) -> Result<Vec<Vec2>, CaseError> {
        let mut out = Vec::new();
        match &self.shape {
            Shape::Rect { x, z } => {
                let nx = lattice_count(&format!("{}_x", self.field), *x, dx)?;
                let nz = lattice_count(&format!("{}_z", self.field), *z, dx)?;
                for j in 0..nz {
                    let zz = z[1] - (j as f64 + 0.5) * dx;
                    for i in 0..nx {
                        out.push([x[0] + (i as f64 + 0.5) * dx, zz]);
                    }
                }
            }
            Shape::Poly(poly) => {
                let (lo, hi) = poly.bounds();
                let first = |a: usize| ((lo[a] - dom_lo[a]) / dx - 0.5).ceil() as i64;
                let last = |a: usize| ((hi[a] - dom_lo[a]) / dx - 0.5).floor() as i64;
                for j in (first(1)..=last(1)).rev() {
                    let zz = dom_lo[1] + (j as f64 + 0.5) * dx;
                    for i in first(0)..=last(0) {
                        let q = [dom_lo[0] + (i as f64 + 0.5) * dx, zz];
                        if poly.contains(q) {
                            out.push(q);
                        }
                    }
                }
            }
        }
        Ok(out)
    }

    pub(super) fn bounds(&self) -> (Vec2, Vec2) {
        match &self.shape {
            Shape::Rect { x, z } => ([x[0], z[0]], [x[1], z[1]]),
            Shape::Poly(p) => p.bounds(),
        }
    }

    /// Whether `q` lies inside the region, farther than `margin` from its outline.
    pub(super) fn holds(&self, q: Vec2, margin: f64) -> bool {
        match &self.shape {
            Shape::Rect { x, z } => {
                q[0] > x[0] + margin
                    && q[0] < x[1] - margin
                    && q[1] > z[0] + margin
                    && q[1] < z[1] - margin
            }
            Shape::Poly(p) => p.contains(q) && p.distance(q) > margin,
        }
    }
}
