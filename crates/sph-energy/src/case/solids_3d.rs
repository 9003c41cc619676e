//! The `[[solids]]` and `[[regions]]` of a 3D case file (a region is water filling a box, a
//! cylinder or a mesh up to `level`). The solids: an axis-aligned box (`x`, `y`, `z`), a circular
//! cylinder (`cylinder = { axis, centre, radius, extent }`) or a closed triangle mesh
//! (`stl = "file.stl"`, relative to the case file, with `scale` and `offset` for a file drawn in
//! other units or at another origin), each with its `name` and `wall` condition.
//!
//! ```toml
//! [[solids]]
//! name = "pile"  cylinder = { axis = "z", centre = [0.5, 0.5], radius = 0.05, extent = [0.0, 0.4] }
//! [[solids]]
//! name = "hull"  stl = "hull.stl"  scale = 0.001  offset = [1.0, 0.5, 0.2]
//! ```

use super::{CaseError, invalid};
use crate::boundary::mesh::TriMesh;
use crate::boundary::walls_nd::{Shape, Solid};
use crate::domain::Side;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn d_no_slip() -> Side {
    Side::NoSlip
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

fn d_one() -> f64 {
    1.0
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solid3dSpec {
    pub name: String,
    #[serde(default = "d_no_slip")]
    pub wall: Side,
    /// A box: its three ranges.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cylinder: Option<CylinderSpec>,
    /// A closed triangle mesh (ASCII or binary STL), relative to the case file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stl: Option<PathBuf>,
    /// The STL's coordinates times `scale` plus `offset` are the case's.
    #[serde(default = "d_one", skip_serializing_if = "is_one")]
    pub scale: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<[f64; 3]>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderSpec {
    /// "x", "y" or "z".
    pub axis: String,
    /// The axis' position in the other two coordinates (in the order x, y, z less the axis).
    pub centre: [f64; 2],
    pub radius: f64,
    /// From where to where along the axis.
    pub extent: [f64; 2],
}

impl Solid3dSpec {
    /// A box solid.
    pub fn cuboid(name: &str, wall: Side, x: [f64; 2], y: [f64; 2], z: [f64; 2]) -> Self {
        Self {
            name: name.into(),
            wall,
            x: Some(x),
            y: Some(y),
            z: Some(z),
            cylinder: None,
            stl: None,
            scale: 1.0,
            offset: None,
        }
    }

    /// A relative `stl` path made absolute against the case file's directory `dir`.
    pub(super) fn resolve(&mut self, dir: &Path) {
        resolve_stl(&mut self.stl, dir);
    }

    /// The solid, checked: exactly one shape, inside the domain `[lo, hi]`, a wall condition;
    /// errors name `solids[k]`'s field.
    pub(super) fn solid(
        &self,
        k: usize,
        lo: [f64; 3],
        hi: [f64; 3],
    ) -> Result<Solid<3>, CaseError> {
        let field = |f: &str| format!("solids[{k}].{f}");
        if !self.wall.is_wall() {
            return Err(invalid(
                &field("wall"),
                format!("{:?}", self.wall),
                "must be \"no-slip\" or \"free-slip\"",
            ));
        }
        let shape = ShapeFields {
            x: self.x,
            y: self.y,
            z: self.z,
            cylinder: self.cylinder.as_ref(),
            stl: self.stl.as_deref(),
            scale: self.scale,
            offset: self.offset,
        }
        .shape(&format!("solids[{k}]"), &self.name, lo, hi)?;
        Ok(Solid {
            name: self.name.clone(),
            shape,
            no_slip: self.wall == Side::NoSlip,
        })
    }
}

/// A relative `stl` path made absolute against the case file's directory `dir` (so that a
/// resumed run, whose case.toml is in its run directory, finds the file).
fn resolve_stl(stl: &mut Option<PathBuf>, dir: &Path) {
    if let Some(p) = stl.as_ref()
        && p.is_relative()
    {
        let joined = dir.join(p);
        *stl = Some(std::path::absolute(&joined).unwrap_or(joined));
    }
}

/// The shape fields of a solid or a region, as the case file gives them.
pub(super) struct ShapeFields<'a> {
    pub x: Option<[f64; 2]>,
    pub y: Option<[f64; 2]>,
    pub z: Option<[f64; 2]>,
    pub cylinder: Option<&'a CylinderSpec>,
    pub stl: Option<&'a Path>,
    pub scale: f64,
    pub offset: Option<[f64; 3]>,
}

impl ShapeFields<'_> {
    /// The shape, checked: exactly one, inside the domain [lo, hi] (errors name `at`'s fields;
    /// `name` the solid's or region's own).
    pub fn shape(
        &self,
        at: &str,
        name: &str,
        lo: [f64; 3],
        hi: [f64; 3],
    ) -> Result<Shape<3>, CaseError> {
        let field = |f: &str| format!("{at}.{f}");
        let boxed = [self.x, self.y, self.z];
        let shapes = usize::from(boxed.iter().any(Option::is_some))
            + usize::from(self.cylinder.is_some())
            + usize::from(self.stl.is_some());
        if shapes != 1 {
            return Err(invalid(
                at,
                name,
                "needs exactly one shape: a box (x, y, z), a cylinder = {...} or stl = \"file\"",
            ));
        }
        let shape = if let Some(c) = &self.cylinder {
            let axis = match c.axis.as_str() {
                "x" => 0,
                "y" => 1,
                "z" => 2,
                other => {
                    return Err(invalid(
                        &field("cylinder.axis"),
                        other,
                        "must be \"x\", \"y\" or \"z\"",
                    ));
                }
            };
            if !(c.radius.is_finite() && c.radius > 0.0) {
                return Err(invalid(
                    &field("cylinder.radius"),
                    c.radius,
                    "must be a positive number",
                ));
            }
            if !(c.extent.iter().all(|v| v.is_finite()) && c.extent[0] < c.extent[1]) {
                return Err(invalid(
                    &field("cylinder.extent"),
                    format!("{:?}", c.extent),
                    "must be [from, to] with from < to",
                ));
            }
            let mut centre = [0.0; 3];
            for (slot, v) in (0..3).filter(|&a| a != axis).zip(c.centre) {
                centre[slot] = v;
            }
            Shape::Cylinder {
                axis,
                centre,
                radius: c.radius,
                from: c.extent[0],
                to: c.extent[1],
            }
        } else if let Some(path) = &self.stl {
            if !(self.scale.is_finite() && self.scale > 0.0) {
                return Err(invalid(
                    &field("scale"),
                    self.scale,
                    "must be a positive number",
                ));
            }
            let mesh = TriMesh::from_stl_placed(path, self.scale, self.offset.unwrap_or([0.0; 3]))
                .map_err(|e| invalid(&field("stl"), path.display(), e.to_string()))?;
            Shape::Mesh(Arc::new(mesh))
        } else {
            let [Some(x), Some(y), Some(z)] = boxed else {
                return Err(invalid(at, name, "a box needs all of x, y and z"));
            };
            Shape::Cuboid {
                lo: [x[0], y[0], z[0]],
                hi: [x[1], y[1], z[1]],
            }
        };
        let (slo, shi) = shape.bounds();
        if !(0..3).all(|a| slo[a] < shi[a] && slo[a] >= lo[a] && shi[a] <= hi[a]) {
            return Err(invalid(
                at,
                name,
                format!("must lie inside the domain (its bounds {slo:?} to {shi:?})"),
            ));
        }
        Ok(shape)
    }
}

/// A `[[regions]]` entry: water at rest filling a box (`x`, `y`, `z`, on its own lattice), or a
/// cylinder or a closed mesh (on the domain's lattice) up to `level` (default the shape's top),
/// with the compressible hydrostatic pressure below its top (docs/theory.md §8.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region3dSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cylinder: Option<CylinderSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stl: Option<PathBuf>,
    #[serde(default = "d_one", skip_serializing_if = "is_one")]
    pub scale: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<[f64; 3]>,
    /// The water's top inside a cylinder or a mesh (default the shape's top).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub level: Option<f64>,
}

impl Region3dSpec {
    /// A box of water.
    pub fn cuboid(x: [f64; 2], y: [f64; 2], z: [f64; 2]) -> Self {
        Self {
            x: Some(x),
            y: Some(y),
            z: Some(z),
            cylinder: None,
            stl: None,
            scale: 1.0,
            offset: None,
            level: None,
        }
    }

    pub(super) fn resolve(&mut self, dir: &Path) {
        resolve_stl(&mut self.stl, dir);
    }

    /// The region's shape and the water's top, checked (errors name `regions[k]`'s fields).
    pub(super) fn shape(
        &self,
        k: usize,
        lo: [f64; 3],
        hi: [f64; 3],
    ) -> Result<(Shape<3>, f64), CaseError> {
        let at = format!("regions[{k}]");
        let shape = ShapeFields {
            x: self.x,
            y: self.y,
            z: self.z,
            cylinder: self.cylinder.as_ref(),
            stl: self.stl.as_deref(),
            scale: self.scale,
            offset: self.offset,
        }
        .shape(&at, "water", lo, hi)?;
        let (slo, shi) = shape.bounds();
        let top = match self.level {
            None => shi[2],
            Some(l) if matches!(shape, Shape::Cuboid { .. }) => {
                return Err(invalid(
                    &format!("{at}.level"),
                    l,
                    "a box of water is filled to its z's top (leave `level` out)",
                ));
            }
            Some(l) if l.is_finite() && l > slo[2] => l.min(shi[2]),
            Some(l) => {
                return Err(invalid(
                    &format!("{at}.level"),
                    l,
                    "must lie above the shape's bottom",
                ));
            }
        };
        Ok((shape, top))
    }
}
