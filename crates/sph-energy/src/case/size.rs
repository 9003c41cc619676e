//! The size of a case before anything is built: its particle counts and the memory of a run
//! (the checks of `validate` and the log's first line).

use super::Case;
use super::WallModelKind;
use super::lattice::{Shape, lattice_count};
use crate::boundary::dummy::DummyWalls;
use crate::domain::geometry::Polygon;

impl Case {
    /// Number of fluid particles of the lattice, exact for rectangles and estimated from the
    /// area for polygons (0 for a malformed region): for the size checks before anything is
    /// built, never for sizing the particle arrays.
    pub fn particle_count(&self) -> usize {
        let dx = self.particles.dx;
        let Ok(regions) = self.fluid_regions() else {
            return 0;
        };
        regions
            .iter()
            .map(|r| match &r.shape {
                Shape::Rect { x, z } => {
                    match (lattice_count("x", *x, dx), lattice_count("z", *z, dx)) {
                        (Ok(nx), Ok(nz)) => nx.saturating_mul(nz),
                        _ => 0,
                    }
                }
                Shape::Poly(poly) => {
                    let n = poly.signed_area() / (dx * dx);
                    if n.is_finite() {
                        n.round() as usize
                    } else {
                        usize::MAX
                    }
                }
            })
            .fold(0usize, |a, b| a.saturating_add(b))
    }

    /// Dummy wall particles the case will lay out (an estimate from the walls' lengths, 0 with
    /// mirrored walls): a wide box with few fluid particles has most of its memory in them.
    pub fn wall_particle_estimate(&self) -> usize {
        let Some(w) = self
            .walls
            .as_ref()
            .filter(|w| w.model == WallModelKind::Dummy)
        else {
            return 0;
        };
        let dx = self.particles.dx;
        let layers =
            w.layers
                .unwrap_or_else(|| DummyWalls::layers_for(2.0 * self.h(), dx)) as f64;
        let d = self.domain();
        let walls = |a: usize| d.sides[a].iter().filter(|s| s.is_wall()).count() as f64;
        // the box: rows behind each wall side, and a square of layers at each corner between
        // two wall sides (DummyWalls::for_box)
        let mut n = walls(1) * walls(0) * layers * layers;
        for a in 0..2 {
            n += walls(a) * layers * (d.length(1 - a) / dx).round();
        }
        // a solid: its rim to the layers' depth, or the whole of it where it is thinner
        for s in &self.solids {
            let Ok(poly) = Polygon::new(&s.polygon) else {
                continue;
            };
            let perimeter: f64 = (0..poly.edges())
                .map(|k| {
                    let (p, q) = poly.edge(k);
                    (q[0] - p[0]).hypot(q[1] - p[1])
                })
                .sum();
            n += (layers * perimeter / dx).min(poly.signed_area() / (dx * dx));
        }
        if n.is_finite() {
            n as usize
        } else {
            usize::MAX
        }
    }

    /// "a run of N particles (and M wall particles)", for the memory check's message.
    pub fn size_phrase(&self) -> String {
        let (n, w) = (self.particle_count(), self.wall_particle_estimate());
        if w == 0 {
            format!("a run of {n} particles")
        } else {
            format!("a run of {n} particles and about {w} wall particles")
        }
    }

    /// Memory a run of the case needs: its fluid and its wall particles
    /// ([`crate::resources::run_bytes`]).
    pub fn run_bytes(&self) -> u64 {
        crate::resources::run_bytes(self.particle_count())
            .saturating_add(crate::resources::wall_bytes(self.wall_particle_estimate()))
    }
}
