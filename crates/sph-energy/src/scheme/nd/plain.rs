//! A 2D scheme in the plain n-dimensional form: the scheme a 2D case runs with over the ranks of
//! a domain decomposition (and on one process with `--plain`, its reference), where the case has
//! only what that form holds: dummy walls of the box, δ-SPH or none, the tank fixed or moving
//! (prescribed, or on the sway or roll rig).

use super::SchemeNd;
use crate::boundary::WallModel;
use crate::boundary::walls_nd::WallsNd;
use crate::scheme::Scheme;
use std::sync::Arc;

/// Why a 2D scheme has no plain form.
fn refuse(what: &str) -> Result<SchemeNd<2>, String> {
    Err(format!(
        "{what}: a 2D case runs in the plain form (over ranks, or --plain) with the dummy walls \
         of its box only, without solids, plates, conserving walls, faces or δ-LES-SPH"
    ))
}

impl SchemeNd<2> {
    /// The plain form of `s` (the same kernel, physics, box, δ and wall particles: its rates
    /// agree with the vectorised passes' to round-off, `tests/three_d.rs`).
    pub fn plain_of(s: &Scheme) -> Result<SchemeNd<2>, String> {
        if s.les.is_some() {
            return refuse("δ-LES-SPH");
        }
        if s.faces.is_some() {
            return refuse("the faces");
        }
        let walls = match s.walls() {
            WallModel::Mirror(w) if w.is_empty() => None,
            WallModel::Mirror(_) => return refuse("mirrored walls (walls.model = \"mirror\")"),
            WallModel::Dummy(dw) => {
                if !dw.solids.is_empty() || !dw.plates.is_empty() {
                    return refuse("solids or plates");
                }
                if dw.conserving.is_some() {
                    return refuse("conserving walls");
                }
                // the layers the case laid: the first count that gives as many wall particles
                let mut l = 1;
                let w = loop {
                    let w = WallsNd::<2>::for_box(&s.domain, dw.dx, l);
                    if w.len() >= dw.pos.len() || l > 64 {
                        break w;
                    }
                    l += 1;
                };
                if w.pos != dw.pos || w.vol != dw.vol || w.no_slip != dw.no_slip {
                    return refuse("walls other than the box's own layers");
                }
                Some(Arc::new(w))
            }
        };
        Ok(SchemeNd {
            delta: s.delta,
            walls,
            planar: s.tank.clone().map(Arc::new),
            ..SchemeNd::new(s.kernel, s.physics, s.domain.clone())
        })
    }
}
