//! Dummy wall particles in `D` dimensions (Adami, Hu & Adams 2012, JCP 231; docs/theory.md
//! §3.3), written once for any dimension: the box's walls and axis-aligned cuboid solids (a
//! container on a tank's floor), their layout, the extrapolated pressure and velocity, and the
//! contact repulsion of §3.3. In 2D the box's layout and the sums are those of
//! [`super::dummy::DummyWalls`] (the polygons, plates and the conserving pair stay 2D there).
//!
//! Each wall particle w with fluid in reach gets, from its fluid neighbours f,
//! p_w = max(0, [Σ_f p_f W_wf + g·Σ_f ρ_f (r_w − r_f) W_wf] / Σ_f W_wf) (Adami eq. 27),
//! ρ_w = ρ0 + p_w/c0², velocity 0 in the continuity and pressure terms, and −ũ_w (no-slip) or
//! ũ_w (free-slip), ũ_w = Σ_f u_f W_wf / Σ_f W_wf, in the viscous term (Adami eq. 22).

use super::contact::CONTACT_KAPPA;
pub use super::solids_nd::{Shape, Solid};
use crate::domain::{Domain, Side};
use crate::kernel::WendlandC2;
use crate::neighbours::CellList;
use crate::particles::Vector;
use rayon::prelude::*;

/// An axis-aligned solid box [lo, hi] (a container model on the floor of SPHERIC test 2).
#[derive(Debug, Clone, PartialEq)]
pub struct Cuboid<const D: usize> {
    pub name: String,
    pub lo: Vector<D>,
    pub hi: Vector<D>,
    pub no_slip: bool,
}

impl<const D: usize> Cuboid<D> {
    /// Whether `p` lies inside (or on) the cuboid.
    pub fn contains(&self, p: Vector<D>) -> bool {
        (0..D).all(|a| p[a] >= self.lo[a] && p[a] <= self.hi[a])
    }
}

/// The wall particles (structure of arrays), the solids they fill and the contact repulsion.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WallsNd<const D: usize> {
    pub pos: Vec<Vector<D>>,
    /// Nominal volume of each wall particle; its mass is ρ0 times it.
    pub vol: Vec<f64>,
    pub no_slip: Vec<bool>,
    /// Which wall: 2a + s the box's side s (0 min, 1 max) along axis a, 2D + k cuboid k.
    pub wall: Vec<u16>,
    /// The solids, in the order of their wall indices.
    pub solids: Vec<Solid<D>>,
    /// The box's walls: (axis, position, +1 at the minimum / −1 at the maximum).
    planes: Vec<(usize, f64, f64)>,
    /// The lattice spacing the walls were laid out with.
    pub dx: f64,
}

/// The wall particles with fluid in reach of one evaluation, as the pairs see them.
#[derive(Debug, Clone, Default)]
pub struct GhostsNd<const D: usize> {
    pub pos: Vec<Vector<D>>,
    /// The velocity of the viscous term (−ũ_w no-slip, ũ_w free-slip).
    pub vel_viscous: Vec<Vector<D>>,
    pub rho: Vec<f64>,
    pub p: Vec<f64>,
    /// m_w/ρ_w.
    pub vol: Vec<f64>,
}

impl<const D: usize> GhostsNd<D> {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    fn clear(&mut self) {
        self.pos.clear();
        self.vel_viscous.clear();
        self.rho.clear();
        self.p.clear();
        self.vol.clear();
    }
}

/// Call `f` with every point of the tensor product of `coords` (axis 0 slowest).
fn for_each_product<const D: usize, T: Copy>(coords: &[Vec<T>; D], mut f: impl FnMut([T; D])) {
    if coords.iter().any(|c| c.is_empty()) {
        return;
    }
    let mut idx = [0usize; D];
    loop {
        f(std::array::from_fn(|a| coords[a][idx[a]]));
        let mut a = D;
        loop {
            if a == 0 {
                return;
            }
            a -= 1;
            idx[a] += 1;
            if idx[a] < coords[a].len() {
                break;
            }
            idx[a] = 0;
        }
    }
}

impl<const D: usize> WallsNd<D> {
    /// The wall particles with `lo ≤ r[axis] ≤ hi`, in their order, every surface kept (a
    /// rank's share of the walls in a domain decomposition; the contact repulsion sees every
    /// surface).
    pub fn within(&self, axis: usize, lo: f64, hi: f64) -> WallsNd<D> {
        let keep: Vec<usize> = (0..self.pos.len())
            .filter(|&i| self.pos[i][axis] >= lo && self.pos[i][axis] <= hi)
            .collect();
        WallsNd {
            pos: keep.iter().map(|&i| self.pos[i]).collect(),
            vol: keep.iter().map(|&i| self.vol[i]).collect(),
            no_slip: keep.iter().map(|&i| self.no_slip[i]).collect(),
            wall: keep.iter().map(|&i| self.wall[i]).collect(),
            solids: self.solids.clone(),
            planes: self.planes.clone(),
            dx: self.dx,
        }
    }

    /// Layers of wall particles that fill the kernel support (depth ≥ support − Δx/2).
    pub fn layers_for(support: f64, dx: f64) -> usize {
        (support / dx).ceil() as usize
    }

    /// Wall particles behind the box's wall sides: `layers` layers at depths (k + ½)Δx beyond
    /// each wall, edges and corners filled, spaced Δ = L/round(L/Δx) along each side.
    pub fn for_box(domain: &Domain<D>, dx: f64, layers: usize) -> Self {
        let mut w = WallsNd {
            dx,
            planes: domain
                .walls()
                .iter()
                .map(|w| (w.axis, w.position, w.inward))
                .collect(),
            ..WallsNd::default()
        };
        // the coordinates along each axis: inside the box, and beyond each side where it is a
        // wall (an open or periodic side has none)
        let coords: [Vec<(f64, f64, Option<usize>)>; D] = std::array::from_fn(|a| {
            let mut c = Vec::new();
            let l = domain.length(a);
            let n = (l / dx).round().max(1.0) as usize;
            let step = l / n as f64;
            for i in 0..n {
                c.push((domain.lo[a] + (i as f64 + 0.5) * step, step, None));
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
                        c.push((x, dx, Some(2 * a + s)));
                    }
                }
            }
            c
        });
        for_each_product(&coords, |pt| {
            // outside along at least one axis, and only beyond wall sides
            let Some(side) = pt.iter().find_map(|c| c.2) else {
                return;
            };
            let no_slip = pt
                .iter()
                .filter_map(|c| c.2)
                .all(|s| domain.sides[s / 2][s % 2] == Side::NoSlip);
            w.pos.push(pt.map(|c| c.0));
            w.vol.push(pt.iter().map(|c| c.1).product());
            w.no_slip.push(no_slip);
            w.wall.push(side as u16);
        });
        w
    }

    /// Fill `solid` with wall particles to `layers` depths below its faces, on its own lattice
    /// (spacing len/round(len/Δx) along each axis, from its corner): the points within
    /// `layers` Δx of a face, those outside `domain` along a wall axis dropped (the box's own
    /// wall particles are there).
    pub fn add_cuboid(&mut self, solid: Cuboid<D>, domain: &Domain<D>, layers: usize) {
        let dx = self.dx;
        let k = (2 * D + self.solids.len()) as u16;
        let depth = layers as f64 * dx;
        let coords: [Vec<(f64, f64)>; D] = std::array::from_fn(|a| {
            let l = solid.hi[a] - solid.lo[a];
            let n = (l / dx).round().max(1.0) as usize;
            let step = l / n as f64;
            (0..n)
                .map(|i| (solid.lo[a] + (i as f64 + 0.5) * step, step))
                .collect()
        });
        for_each_product(&coords, |pt| {
            let p = pt.map(|c| c.0);
            let inside_box =
                (0..D).all(|a| domain.periodic(a) || (p[a] > domain.lo[a] && p[a] < domain.hi[a]));
            let near_face =
                (0..D).any(|a| p[a] - solid.lo[a] < depth || solid.hi[a] - p[a] < depth);
            if inside_box && near_face {
                self.pos.push(p);
                self.vol.push(pt.iter().map(|c| c.1).product());
                self.no_slip.push(solid.no_slip);
                self.wall.push(k);
            }
        });
        self.solids.push(Solid {
            name: solid.name,
            shape: Shape::Cuboid {
                lo: solid.lo,
                hi: solid.hi,
            },
            no_slip: solid.no_slip,
        });
    }

    /// Fill a solid with wall particles: a cuboid on its own lattice ([`WallsNd::add_cuboid`]),
    /// a cylinder or a mesh on the domain's lattice to `layers` Δx below its surface.
    pub fn add_solid(&mut self, solid: Solid<D>, domain: &Domain<D>, layers: usize) {
        if let Shape::Cuboid { lo, hi } = solid.shape {
            let c = Cuboid {
                name: solid.name,
                lo,
                hi,
                no_slip: solid.no_slip,
            };
            return self.add_cuboid(c, domain, layers);
        }
        let k = (2 * D + self.solids.len()) as u16;
        let dx = self.dx;
        for p in solid.shape.lattice_fill(domain, dx, layers as f64 * dx) {
            self.pos.push(p);
            self.vol.push(dx.powi(D as i32));
            self.no_slip.push(solid.no_slip);
            self.wall.push(k);
        }
        self.solids.push(solid);
    }

    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// The solid `p` lies in, if any.
    pub fn solid_at(&self, p: Vector<D>) -> Option<usize> {
        self.solids.iter().position(|s| s.shape.contains(p))
    }

    /// The wall particles with fluid in reach, with their extrapolated pressure and velocities
    /// (module docs). `cells` is the fluid's cell list, `vel`, `p` and `rho` the fluid's data in
    /// its cell order, `g` the gravity each wall particle sees (a moving tank's apparent gravity
    /// at its place).
    #[allow(clippy::too_many_arguments)]
    pub fn extrapolate(
        &self,
        kernel: &WendlandC2,
        cells: &CellList<D>,
        vel: &[Vector<D>],
        p: &[f64],
        rho: &[f64],
        g: &(dyn Fn(Vector<D>) -> Vector<D> + Sync),
        rho0: f64,
        c0: f64,
        out: &mut GhostsNd<D>,
    ) {
        out.clear();
        let sums: Vec<Option<(f64, Vector<D>)>> = self
            .pos
            .par_iter()
            .with_min_len(256)
            .map(|&rw| {
                let g = g(rw);
                let (mut sw, mut sp, mut su) = (0.0, 0.0, [0.0; D]);
                // d = r_w − r_f (minimum image)
                cells.for_each_sorted_neighbour(rw, |f, d, r2| {
                    let w = kernel.w_r2(r2);
                    let mut gd = g[0] * d[0];
                    for a in 1..D {
                        gd += g[a] * d[a];
                    }
                    sw += w;
                    sp += (p[f] + rho[f] * gd) * w;
                    for a in 0..D {
                        su[a] += vel[f][a] * w;
                    }
                });
                (sw > 0.0).then(|| ((sp / sw).max(0.0), su.map(|u| u / sw)))
            })
            .collect();
        for (j, s) in sums.into_iter().enumerate() {
            let Some((pw, ut)) = s else { continue };
            let rho_w = crate::physics::density(c0, rho0, pw);
            out.pos.push(self.pos[j]);
            out.vel_viscous
                .push(if self.no_slip[j] { ut.map(|u| -u) } else { ut });
            out.p.push(pw);
            out.rho.push(rho_w);
            out.vol.push(rho0 * self.vol[j] / rho_w);
        }
    }

    /// The contact range δ = Δx/4 and strength A = κ c0²/Δx (docs/theory.md §3.3).
    fn contact_constants(&self, c0: f64) -> (f64, f64) {
        (0.25 * self.dx, CONTACT_KAPPA * c0 * c0 / self.dx)
    }

    /// Call `f(d, n)` for every wall surface within `reach` of `p`: its distance and the unit
    /// vector from its nearest point to `p` (the box's planes; the solids' surfaces, for `p`
    /// outside them).
    fn surfaces(&self, p: Vector<D>, reach: f64, mut f: impl FnMut(f64, Vector<D>)) {
        for &(axis, pos, inward) in &self.planes {
            let d = (p[axis] - pos) * inward;
            if d < reach {
                let mut n = [0.0; D];
                n[axis] = inward;
                f(d, n);
            }
        }
        for s in &self.solids {
            s.shape.surfaces(p, reach, &mut f);
        }
    }

    /// The contact repulsion on a fluid particle at `p`, a_n = A (δ/d − 1)² along each wall
    /// surface's normal within δ (docs/theory.md §3.3).
    pub fn contact(&self, p: Vector<D>, c0: f64) -> Vector<D> {
        let (range, strength) = self.contact_constants(c0);
        let mut a = [0.0; D];
        self.surfaces(p, range, |d, n| {
            let q = range / d.max(1e-3 * range) - 1.0;
            let push = strength * q * q;
            for k in 0..D {
                a[k] += push * n[k];
            }
        });
        a
    }

    /// The largest rate v_n/d at which a particle at `p` with velocity `u` closes on a wall
    /// surface within 8δ (docs/theory.md §4.3, as [`super::dummy::Contact::approach_rate`]).
    pub fn approach_rate(&self, p: Vector<D>, u: Vector<D>, c0: f64) -> f64 {
        let (range, _) = self.contact_constants(c0);
        let floor = 1e-3 * range;
        let mut rate: f64 = 0.0;
        self.surfaces(p, 8.0 * range, |d, n| {
            let vn = -(0..D).map(|k| u[k] * n[k]).sum::<f64>();
            if vn > 0.0 {
                rate = rate.max(vn / d.max(floor));
            }
        });
        rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::dummy::DummyWalls;

    fn tank<const D: usize>() -> Domain<D> {
        let mut sides = [[Side::NoSlip; 2]; D];
        sides[D - 1][1] = Side::Open;
        Domain {
            lo: [0.0; D],
            hi: std::array::from_fn(|a| match (a, D) {
                (0, _) => 1.0,
                (1, 3) => 0.4,
                _ => 0.6,
            }),
            sides,
        }
    }

    #[test]
    fn the_2d_box_is_laid_out_as_the_2d_model_lays_it() {
        let d = tank::<2>();
        let (a, b) = (
            WallsNd::for_box(&d, 0.05, 3),
            DummyWalls::for_box(&d, 0.05, 3),
        );
        assert_eq!(a.pos, b.pos);
        assert_eq!(a.vol, b.vol);
        assert_eq!(a.no_slip, b.no_slip);
        assert_eq!(a.wall, b.wall);
    }

    #[test]
    fn the_3d_walls_fill_the_layers_behind_each_wall_once() {
        // 1 × 0.4 × 0.6 open at the top, Δx 0.05, 3 layers: the lattice of the box grown by
        // 3Δx on each wall side, less the box itself, every point once
        let d = tank::<3>();
        let w = WallsNd::for_box(&d, 0.05, 3);
        let outer = (20 + 6) * (8 + 6) * (12 + 3);
        assert_eq!(w.len(), outer - 20 * 8 * 12);
        let vol: f64 = w.vol.iter().sum();
        let expect = (1.3 * 0.7 * 0.75) - (1.0 * 0.4 * 0.6);
        assert!((vol - expect).abs() < 1e-12, "{vol} {expect}");
        let mut p = w.pos.clone();
        p.sort_by(|a, b| a.partial_cmp(b).unwrap());
        p.dedup();
        assert_eq!(p.len(), w.len());
        assert!(w.pos.iter().all(|q| q[2] < 0.6));
    }

    #[test]
    fn a_cuboid_is_filled_to_its_depth_and_pushes_from_every_face() {
        let d = tank::<3>();
        let mut w = WallsNd::for_box(&d, 0.02, 2);
        let n0 = w.len();
        let c = Cuboid {
            name: "box".into(),
            lo: [0.4, 0.1, 0.0],
            hi: [0.56, 0.3, 0.16],
            no_slip: true,
        };
        w.add_cuboid(c.clone(), &d, 2);
        // its 8 × 10 × 8 lattice less the core more than two layers deep, 4 × 6 × 4 (the
        // layer on the floor kept too: it is inside the domain)
        assert_eq!(w.len() - n0, 8 * 10 * 8 - 4 * 6 * 4);
        assert_eq!(w.solid_at([0.5, 0.2, 0.1]), Some(0));
        assert_eq!(w.solid_at([0.3, 0.2, 0.1]), None);
        let c0 = 10.0;
        let gap = 0.1 * w.dx;
        let a = w.contact([c.hi[0] + gap, 0.2, 0.08], c0);
        assert!(a[0] > 0.0 && a[1] == 0.0 && a[2] == 0.0, "{a:?}");
        let a = w.contact([0.5, 0.2, c.hi[2] + gap], c0);
        assert!(a[2] > 0.0 && a[0] == 0.0, "{a:?}");
        let a = w.contact([0.5, c.lo[1] - gap, 0.08], c0);
        assert!(a[1] < 0.0, "{a:?}");
        assert_eq!(w.contact([0.5, 0.2, 0.3], c0), [0.0; 3]);
        assert!(w.approach_rate([0.5, 0.2, c.hi[2] + gap], [0.0, 0.0, -1.0], c0) > 0.0);
        assert_eq!(
            w.approach_rate([0.5, 0.2, c.hi[2] + gap], [0.0, 0.0, 1.0], c0),
            0.0
        );
    }
}
