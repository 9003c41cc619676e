//! Fixed dummy wall particles with extrapolated pressure (Adami, Hu & Adams 2012, JCP 231,
//! "A generalized wall boundary condition for smoothed particle hydrodynamics"; docs/theory.md
//! §3.3), for walls that the flow hits: the box's walls and polygonal solids.
//!
//! The wall particles fill the solid to the depth of the kernel support and never move. At every
//! right-hand-side evaluation each wall particle w with fluid in reach gets, from its fluid
//! neighbours f (Shepard sums),
//!
//! * the pressure p_w = [Σ_f p_f W_wf + g·Σ_f ρ_f (r_w − r_f) W_wf] / Σ_f W_wf (Adami eq. 27,
//!   with g − a_w the apparent gravity of the tank frame at r_w, docs/theory.md §10.1), and
//!   ρ_w = ρ0 + p_w/c0²;
//! * the wall velocity u_w = 0 in the continuity equation and the pressure term;
//! * in the viscous term 2u_w − ũ_w = −ũ_w at a no-slip wall, ũ_w = Σ_f u_f W_wf / Σ_f W_wf
//!   (Adami eq. 22), and ũ_w itself at a free-slip wall (no velocity jump, no shear).
//!
//! They then enter the rates pass as the mirrored ghosts do ([`super::Ghosts`]), so the
//! wall's pressure power P_wall,p and its viscous power P_visc,wall are summed exactly as there
//! (docs/theory.md §3.2), and the energy budget keeps its closure.

pub use super::contact::{CONTACT_KAPPA, Contact};
use super::dummy_lanes::FluidColumns;
use super::{DIM, Vec2};
use super::{GhostParams, Ghosts};
use crate::domain::geometry::{Occluders, Plate, Polygon};
use crate::domain::{Domain, Side};
use crate::kernel::WendlandC2;
use crate::neighbours::CellList;
use rayon::prelude::*;

/// A named solid: its polygon and whether its wall is no-slip.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    pub name: String,
    pub polygon: Polygon,
    pub no_slip: bool,
}

/// The wall particles (structure of arrays) and the solids they fill.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DummyWalls {
    pub pos: Vec<Vec2>,
    /// Nominal volume (area) of each wall particle; its mass is ρ0 times it.
    pub vol: Vec<f64>,
    pub no_slip: Vec<bool>,
    /// Which wall: 0 … 3 the box's x_min, x_max, z_min, z_max sides, 4 + k solid k.
    pub wall: Vec<u16>,
    pub solids: Vec<Solid>,
    /// The thin plates (their wall particles' `wall` is [`PLATE_WALL`] + k).
    pub plates: Vec<PlateWall>,
    /// Per wall particle: 0, or 1 + 2k + f for face f of plate k (seen only by the fluid on
    /// that face's side).
    pub face: Vec<u32>,
    /// The plates as the pairs see them: an end on a wall or a solid carried on into it, so that
    /// the wall particles under a plate's foot are cut off from the fluid on its other face.
    pub occluders: Occluders,
    /// The lattice spacing the walls were laid out with.
    pub dx: f64,
    /// The conserving pressure pair's reference fills (docs/theory.md §3.5), `None` for Adami's
    /// extrapolated pressure.
    pub conserving: Option<super::conserving::WallFill>,
}

/// The `wall` of plate k's particles is `PLATE_WALL + k` (after the box's 0–3 and the solids').
pub const PLATE_WALL: u16 = 0x8000;

/// A named thin plate and its wall condition.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateWall {
    pub name: String,
    pub plate: Plate,
    pub no_slip: bool,
}

/// The name of wall `w` (see [`DummyWalls::wall`]).
pub fn wall_name(solids: &[Solid], w: u16) -> String {
    match w {
        0..=3 => format!(
            "the box's {}_{} wall",
            ["x", "z"][w as usize / 2],
            ["min", "max"][w as usize % 2]
        ),
        w if w >= PLATE_WALL => format!("plate {}", w - PLATE_WALL),
        _ => format!("solid `{}`", solids[w as usize - 4].name),
    }
}

impl DummyWalls {
    /// Layers of wall particles that fill the kernel support (depth ≥ support − Δx/2).
    pub fn layers_for(support: f64, dx: f64) -> usize {
        (support / dx).ceil() as usize
    }

    /// Wall particles behind the box's wall sides: `layers` rows at depths (k + ½)Δx beyond each
    /// wall, corners filled, spaced Δ = L/round(L/Δx) along each side.
    pub fn for_box(domain: &Domain, dx: f64, layers: usize) -> Self {
        let mut w = DummyWalls {
            dx,
            ..DummyWalls::default()
        };
        // the coordinates along each axis: inside the box, and beyond each side where it is a
        // wall (an open or periodic side has none)
        let mut coords: [Vec<(f64, f64, Option<usize>)>; DIM] = [Vec::new(), Vec::new()];
        for a in 0..DIM {
            let l = domain.length(a);
            let n = (l / dx).round().max(1.0) as usize;
            let step = l / n as f64;
            for i in 0..n {
                coords[a].push((domain.lo[a] + (i as f64 + 0.5) * step, step, None));
            }
            for (s, side) in domain.sides[a].iter().enumerate() {
                if side.is_wall() {
                    for k in 0..layers {
                        let d = (k as f64 + 0.5) * dx;
                        let x = if s == 0 {
                            domain.lo[a] - d
                        } else {
                            domain.hi[a] + d
                        };
                        coords[a].push((x, dx, Some(2 * a + s)));
                    }
                }
            }
        }
        for &(x, sx, wx) in &coords[0] {
            for &(z, sz, wz) in &coords[1] {
                // outside along at least one axis, and only beyond wall sides
                let Some(side) = wx.or(wz) else { continue };
                let no_slip = [wx, wz]
                    .iter()
                    .flatten()
                    .all(|&s| domain.sides[s / 2][s % 2] == Side::NoSlip);
                w.pos.push([x, z]);
                w.vol.push(sx * sz);
                w.no_slip.push(no_slip);
                w.wall.push(side as u16);
            }
        }
        w
    }

    /// Fill `solid` with wall particles to `layers` depths (k + ½)Δx below its boundary: rows
    /// parallel to each edge, and arcs around each vertex where the solid wraps round the fluid;
    /// every particle keeps the edge or vertex it is nearest to, so corners are neither doubled
    /// nor left open. Particles outside `domain` along a wall axis are dropped (the box's own
    /// wall particles are there).
    pub fn add_solid(&mut self, solid: Solid, domain: &Domain, dx: f64, layers: usize) {
        let k_solid = 4 + self.solids.len() as u16;
        let poly = &solid.polygon;
        let n = poly.edges();
        let tol = 1e-9 * dx;
        // a particle of edge `own` (usize::MAX: of a vertex arc, as near to its two edges as to
        // the vertex) at `depth` is kept where no other edge is nearer; on a tie between two
        // edges (the bisector of a corner) the lower edge keeps it
        let keep = |q: Vec2, depth: f64, own: usize| -> bool {
            poly.contains(q)
                && (0..n).filter(|&j| j != own).all(|j| {
                    let dj = poly.edge_distance(j, q).0;
                    dj > depth + tol || (dj >= depth - tol && (own == usize::MAX || j > own))
                })
                && (0..DIM).all(|a| {
                    domain.periodic(a)
                        || domain.sides[a].iter().all(|s| !s.is_wall())
                        || (q[a] >= domain.lo[a] && q[a] <= domain.hi[a])
                })
        };
        let mut push = |q: Vec2, vol: f64| {
            self.pos.push(q);
            self.vol.push(vol);
            self.no_slip.push(solid.no_slip);
            self.wall.push(k_solid);
        };
        for e in 0..n {
            let (a, b) = poly.edge(e);
            let t = [b[0] - a[0], b[1] - a[1]];
            let len = t[0].hypot(t[1]);
            let t = [t[0] / len, t[1] / len];
            let out = poly.outward_normal(e);
            let ns = (len / dx).round().max(1.0) as usize;
            let step = len / ns as f64;
            for k in 0..layers {
                let d = (k as f64 + 0.5) * dx;
                for m in 0..ns {
                    let s = (m as f64 + 0.5) * step;
                    let q = [a[0] + s * t[0] - d * out[0], a[1] + s * t[1] - d * out[1]];
                    if keep(q, d, e) {
                        push(q, step * dx);
                    }
                }
            }
        }
        for v in 0..n {
            let prev = (v + n - 1) % n;
            let (a, b) = poly.edge(prev);
            let (_, c) = poly.edge(v);
            let (e0, e1) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
            // a right turn of the counter-clockwise boundary: the solid wraps round the vertex
            if e0[0] * e1[1] - e0[1] * e1[0] >= 0.0 {
                continue;
            }
            let (n0, n1) = (poly.outward_normal(prev), poly.outward_normal(v));
            let (i0, i1) = ([-n0[0], -n0[1]], [-n1[0], -n1[1]]);
            let sweep = (i0[0] * i1[1] - i0[1] * i1[0]).atan2(i0[0] * i1[0] + i0[1] * i1[1]);
            let th0 = i0[1].atan2(i0[0]);
            for k in 0..layers {
                let r = (k as f64 + 0.5) * dx;
                let na = (sweep.abs() * r / dx).round() as usize;
                if na == 0 {
                    continue;
                }
                let dth = sweep / na as f64;
                for m in 0..na {
                    let th = th0 + (m as f64 + 0.5) * dth;
                    let q = [b[0] + r * th.cos(), b[1] + r * th.sin()];
                    if keep(q, r, usize::MAX) {
                        push(q, r * dth.abs() * dx);
                    }
                }
            }
        }
        self.solids.push(solid);
    }

    /// Lay out plate `plate` (docs/theory.md §3.4): for each face, `layers` rows at depths
    /// (k + ½)Δx behind the plate as that face's fluid sees it (on the other face's side),
    /// spaced Δ = L/round(L/Δx) along it, seen only by the fluid on that face's side. An end
    /// that rests on a wall or a solid is carried on into it by the layers' depth: there the
    /// plate's rows fill the corner that the box's (or the solid's) particles leave, which the
    /// plate cuts off from this face.
    pub fn add_plate(&mut self, plate: PlateWall, domain: &Domain, dx: f64, layers: usize) {
        let k = self.plates.len() as u32;
        let pl = plate.plate;
        let t = [pl.b[0] - pl.a[0], pl.b[1] - pl.a[1]];
        let len = t[0].hypot(t[1]);
        let t = [t[0] / len, t[1] / len];
        let (lo, hi) = (domain.lo, domain.hi);
        let on_wall = |e: Vec2| {
            let near = 0.5 * dx;
            (0..DIM).any(|a| {
                (domain.sides[a][0].is_wall() && e[a] - lo[a] < near)
                    || (domain.sides[a][1].is_wall() && hi[a] - e[a] < near)
            }) || self
                .solids
                .iter()
                .any(|s| s.polygon.contains(e) || s.polygon.distance(e) < near)
        };
        let depth = layers as f64 * dx;
        let (ext_a, ext_b) = (
            if on_wall(pl.a) { depth } else { 0.0 },
            if on_wall(pl.b) { depth } else { 0.0 },
        );
        let ns = (len / dx).round().max(1.0) as usize;
        let step = len / ns as f64;
        // whole steps into the walls, so that the rows keep their spacing through the ends
        let (na, nb) = (
            (ext_a / step).round() as usize,
            (ext_b / step).round() as usize,
        );
        let a0 = [
            pl.a[0] - na as f64 * step * t[0],
            pl.a[1] - na as f64 * step * t[1],
        ];
        for face in 0..2u32 {
            // behind face 0 (which looks along +n) is −n
            let back = if face == 0 { -1.0 } else { 1.0 };
            for j in 0..layers {
                let d = (j as f64 + 0.5) * dx;
                for m in 0..na + ns + nb {
                    let sa = (m as f64 + 0.5) * step;
                    let q = [
                        a0[0] + sa * t[0] + back * d * pl.n[0],
                        a0[1] + sa * t[1] + back * d * pl.n[1],
                    ];
                    self.pos.push(q);
                    self.vol.push(step * dx);
                    self.no_slip.push(plate.no_slip);
                    self.wall.push(PLATE_WALL + k as u16);
                    self.face.resize(self.pos.len() - 1, 0);
                    self.face.push(1 + 2 * k + face);
                }
            }
        }
        // for the pairs: the plate carried on through its ends on walls, a spacing farther
        let (ea, eb) = (
            if ext_a > 0.0 { depth + dx } else { 0.0 },
            if ext_b > 0.0 { depth + dx } else { 0.0 },
        );
        self.occluders.plates.push(Plate::new(
            [pl.a[0] - ea * t[0], pl.a[1] - ea * t[1]],
            [pl.b[0] + eb * t[0], pl.b[1] + eb * t[1]],
        ));
        // a point sees a plate's wall particles (as deep as `depth` behind it) from a kernel
        // support (< depth + Δx) away: twice that covers every pair that involves a plate
        self.occluders.reach = 2.0 * (depth + dx);
        self.plates.push(plate);
    }

    /// The face tag of wall particle `j` (0: any fluid sees it).
    #[inline]
    pub fn face_of(&self, j: usize) -> u32 {
        self.face.get(j).copied().unwrap_or(0)
    }

    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Whether `p` is outside the fluid domain: inside a solid (its index), else `None`.
    pub fn solid_at(&self, p: Vec2) -> Option<usize> {
        self.solids.iter().position(|s| s.polygon.contains(p))
    }

    /// Call `f(fluid index, r_w − r_f, W_wf)` for each fluid particle that wall particle `j`
    /// sees within the support: a plate's particle only the fluid on its own face's side of the
    /// plate's strip (the plate carried on into the walls it rests on), any other the fluid that
    /// no plate separates it from (§3.4). `cells` is the fluid's cell list.
    pub(super) fn for_each_fluid(
        &self,
        j: usize,
        kernel: &WendlandC2,
        cells: &CellList,
        mut f: impl FnMut(usize, Vec2, f64),
    ) {
        let rw = self.pos[j];
        cells.for_each_neighbour(rw, |i, d, r2| {
            if self.sees(j, [rw[0] - d[0], rw[1] - d[1]]) {
                f(i, d, kernel.w_r2(r2));
            }
        });
    }

    /// Whether wall particle `j` sees the point `q` (at its minimum image next to it): a plate's
    /// particle on its own face's side of the plate's strip, any other where no plate separates
    /// them (§3.4).
    #[inline]
    pub(super) fn sees(&self, j: usize, q: Vec2) -> bool {
        let rw = self.pos[j];
        match self.face_of(j) {
            0 => !(self.occluders.near(rw) && self.occluders.blocked(rw, q)),
            tag => self.occluders.plates[((tag - 1) / 2) as usize].shows((tag - 1) % 2, q),
        }
    }

    /// The wall particles with fluid in reach, as ghosts with their pressure (extrapolated, or
    /// the conserving model's from their fill) and velocities (module docs). `cells` is the
    /// fluid's cell list and `cols` the fluid's data in its cell order; `avx2` selects the AVX2
    /// form of the sums ([`super::dummy_lanes`]).
    pub fn extrapolate(
        &self,
        kernel: &WendlandC2,
        params: &GhostParams,
        cells: &CellList,
        cols: &FluidColumns,
        avx2: bool,
        out: &mut Ghosts,
    ) {
        out.clear();
        if self.is_empty() {
            return;
        }
        let gravity = params.gravity;
        let fill = self.conserving.as_ref();
        // (p_w, ũ_w) of each wall particle, in parallel; then kept in order
        let state: Vec<Option<(f64, Vec2)>> = self
            .pos
            .par_iter()
            .with_min_len(256)
            .enumerate()
            .map(|(j, &rw)| {
                // the apparent gravity at the wall particle (Adami eq. 27's g − a_w, §10.1)
                let s = self.wall_sums(j, kernel, cells, cols, gravity.at(rw), avx2);
                let pw = match fill {
                    Some(fill) => fill.pressure(j, s.m, params.rho0, params.c0),
                    None => (s.p / s.w).max(0.0),
                };
                (s.w > 0.0).then(|| (pw, [s.u[0] / s.w, s.u[1] / s.w]))
            })
            .collect();
        for (j, s) in state.into_iter().enumerate() {
            let Some((pw, ut)) = s else { continue };
            out.pos.push(self.pos[j]);
            out.vel_mirror.push([0.0, 0.0]);
            out.vel_viscous.push(if self.no_slip[j] {
                [-ut[0], -ut[1]]
            } else {
                ut
            });
            out.p.push(pw);
            // the conserving pair takes the wall particle's nominal volume (§3.5)
            out.rho.push(match fill {
                Some(_) => params.rho0,
                None => crate::physics::density(params.c0, params.rho0, pw),
            });
            out.mass.push(params.rho0 * self.vol[j]);
            out.parent.push(j);
            if !self.plates.is_empty() {
                out.face.push(self.face_of(j));
            }
        }
    }

    /// [`DummyWalls::extrapolate`] from the fluid's data in particle order (`vel`, `p`, `rho`,
    /// `mass`), gathered here into the cell order of `cells`.
    #[allow(clippy::too_many_arguments)]
    pub fn extrapolate_from_particles(
        &self,
        kernel: &WendlandC2,
        params: &GhostParams,
        cells: &CellList,
        vel: &[Vec2],
        p: &[f64],
        rho: &[f64],
        mass: &[f64],
        avx2: bool,
        out: &mut Ghosts,
    ) {
        let order = cells.order();
        let col = |f: &dyn Fn(usize) -> f64| -> Vec<f64> { order.iter().map(|&i| f(i)).collect() };
        let spos = cells.sorted_positions();
        let (x, z): (Vec<f64>, Vec<f64>) = spos.iter().map(|q| (q[0], q[1])).unzip();
        let (ux, uz) = (col(&|i| vel[i][0]), col(&|i| vel[i][1]));
        let (ps, rhos, ms) = (col(&|i| p[i]), col(&|i| rho[i]), col(&|i| mass[i]));
        let cols = FluidColumns {
            x: &x,
            z: &z,
            ux: &ux,
            uz: &uz,
            p: &ps,
            rho: &rhos,
            mass: &ms,
        };
        self.extrapolate(kernel, params, cells, &cols, avx2, out);
    }
}

#[cfg(test)]
#[path = "dummy_tests.rs"]
mod tests;
