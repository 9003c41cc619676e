//! The 3D case file: a 2D case's tables with a `y` axis and three-component vectors, read when
//! `[domain]` has `y` (docs/theory.md §11). Water starts at rest in boxes (`[[regions]]`) with
//! the compressible hydrostatic pressure below each box's top (docs/theory.md §8.1); solids are
//! axis-aligned boxes, cylinders and closed STL meshes ([`super::solids_3d`]); gauges are
//! pressure points and water-height lines.
//!
//! ```toml
//! name = "dam-break-3d"
//! [domain]
//! x = [0.0, 3.22]  y = [0.0, 1.0]  z = [0.0, 1.0]
//! x_min = "no-slip" x_max = "no-slip" y_min = "no-slip" y_max = "no-slip"
//! z_min = "no-slip" z_max = "open"
//! [fluid]
//! rho0 = 1000.0  c0 = 32.9  nu = 1e-6  gravity = [0.0, 0.0, -9.81]
//! [particles]
//! dx = 0.0275      # h_over_dx = 2.0
//! [[regions]]
//! x = [1.992, 3.22]  y = [0.0, 1.0]  z = [0.0, 0.55]
//! [[solids]]
//! name = "box"  x = [0.6635, 0.8245]  y = [0.2985, 0.7015]  z = [0.0, 0.161]
//! [time]
//! t_end = 6.0  energy_interval = 0.01  snapshot_interval = 0.1  # gauge_interval, courant_acoustic
//! [delta_sph]
//! delta = 0.1
//! [[probes]]
//! name = "P1"  at = [0.8245, 0.4745, 0.021]      # a pressure point
//! [[probes]]
//! name = "H2"  height = [0.992, 0.5]             # the water height along a vertical line
//! ```

pub use super::solids_3d::{CylinderSpec, Region3dSpec, Solid3dSpec};
pub use super::tank_3d::Tank3dSpec;
use super::{CaseError, invalid};
use crate::boundary::walls_nd::{Shape, WallsNd};
use crate::domain::{Domain, Side};
use crate::kernel::WendlandC2;
use crate::ledger::Budget;
use crate::particles::{State, Vector};
use crate::scheme::Physics;
use crate::scheme::nd::SchemeNd;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case3d {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub domain: Domain3dSpec,
    pub fluid: Fluid3dSpec,
    pub particles: Particles3dSpec,
    pub regions: Vec<Region3dSpec>,
    #[serde(default)]
    pub solids: Vec<Solid3dSpec>,
    pub time: Time3dSpec,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta_sph: Option<Delta3dSpec>,
    /// Settle the water in the scheme's own equilibrium before t = 0 (docs/theory.md §4.4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub packing: Option<super::PackingSpec>,
    /// A prescribed six-degree-of-freedom motion of the tank ([`super::tank_3d`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tank: Option<Tank3dSpec>,
    #[serde(default)]
    pub probes: Vec<Probe3dSpec>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain3dSpec {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub z: [f64; 2],
    pub x_min: Side,
    pub x_max: Side,
    pub y_min: Side,
    pub y_max: Side,
    pub z_min: Side,
    pub z_max: Side,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid3dSpec {
    pub rho0: f64,
    pub c0: f64,
    pub nu: f64,
    pub gravity: [f64; 3],
}

fn d_h_over_dx() -> f64 {
    2.0
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Particles3dSpec {
    pub dx: f64,
    /// h/Δx (default 2: the cubic lattice settles, docs/theory.md §11).
    #[serde(default = "d_h_over_dx")]
    pub h_over_dx: f64,
}

/// A box [x0, x1] × [y0, y1] × [z0, z1].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Box3dSpec {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub z: [f64; 2],
}

fn d_courant_3d() -> f64 {
    1.0
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Time3dSpec {
    pub t_end: f64,
    pub energy_interval: f64,
    pub snapshot_interval: f64,
    /// Gauges at the first step end past each multiple (default: `energy_interval`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gauge_interval: Option<f64>,
    /// C_a of docs/theory.md §4.3 (default 1).
    #[serde(default = "d_courant_3d")]
    pub courant_acoustic: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Delta3dSpec {
    pub delta: f64,
}

/// A gauge: a pressure point `at`, a wall patch `patch` = [corner, opposite corner] (an
/// axis-aligned rectangle: one coordinate the same at both corners) whose mean pressure it
/// reads, as a transducer of finite size does, or the water height along the vertical line
/// through `height` = [x, y].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Probe3dSpec {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub patch: Option<[[f64; 3]; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<[f64; 2]>,
}

/// A gauge of a 3D run.
#[derive(Debug, Clone, PartialEq)]
pub enum Gauge3d {
    /// The pressure at a point (on a wall: the Shepard mean with the hydrostatic head).
    Pressure { name: String, at: Vector<3> },
    /// The mean pressure over the points of a wall patch (a dry point reads 0).
    Patch {
        name: String,
        points: Vec<Vector<3>>,
    },
    /// The water height along the vertical line through (x, y), from `floor` to `top`.
    Height {
        name: String,
        x: f64,
        y: f64,
        floor: f64,
        top: f64,
    },
}

impl Gauge3d {
    pub fn name(&self) -> &str {
        match self {
            Gauge3d::Pressure { name, .. }
            | Gauge3d::Patch { name, .. }
            | Gauge3d::Height { name, .. } => name,
        }
    }
}

/// What a 3D run starts from: the scheme, the particles at rest, the spacing and the gauges.
#[derive(Debug, Clone)]
pub struct Setup3d {
    pub scheme: SchemeNd<3>,
    pub state: State<3>,
    pub dx: f64,
    pub gauges: Vec<Gauge3d>,
}

/// The case's smoothing length.
fn kernel_h(case: &Case3d) -> f64 {
    case.particles.h_over_dx * case.particles.dx
}

/// The sampling points of the rectangle with opposite corners a and b: a grid at most `step`
/// apart along its two sides, at the centres of its cells.
fn patch_points(a: Vector<3>, b: Vector<3>, step: f64) -> Vec<Vector<3>> {
    let n: [usize; 3] =
        std::array::from_fn(|i| ((b[i] - a[i]).abs() / step).ceil().max(1.0) as usize);
    let mut out = Vec::new();
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let f = [i, j, k].map(|q| q as f64 + 0.5);
                out.push(std::array::from_fn(|c| {
                    if a[c] == b[c] {
                        a[c]
                    } else {
                        a[c] + (b[c] - a[c]) * f[c] / n[c] as f64
                    }
                }));
            }
        }
    }
    out
}

/// Whether `text` is a 3D case: its `[domain]` table has `y`.
pub fn is_3d(text: &str) -> bool {
    toml::from_str::<toml::Table>(text)
        .ok()
        .and_then(|t| {
            t.get("domain")
                .and_then(|d| d.as_table())
                .map(|d| d.contains_key("y"))
        })
        .unwrap_or(false)
}

impl Case3d {
    /// Read and check a 3D case file (errors carry the file position or the field).
    pub fn from_file(path: &Path) -> Result<Self, CaseError> {
        let text = std::fs::read_to_string(path).map_err(|source| CaseError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let mut case: Case3d = toml::from_str(&text)
            .map_err(|e| super::parse_error(&e, &text, &path.display().to_string()))?;
        // a solid's STL file is found beside the case file, wherever the run goes on
        let dir = path.parent().unwrap_or(Path::new("."));
        for s in &mut case.solids {
            s.resolve(dir);
        }
        for r in &mut case.regions {
            r.resolve(dir);
        }
        case.check()?;
        Ok(case)
    }

    pub fn from_toml(text: &str) -> Result<Self, CaseError> {
        Self::from_toml_named(text, "<text>")
    }

    fn from_toml_named(text: &str, path: &str) -> Result<Self, CaseError> {
        let case: Case3d = toml::from_str(text).map_err(|e| super::parse_error(&e, text, path))?;
        case.check()?;
        Ok(case)
    }

    fn any_periodic(&self) -> bool {
        self.sides().iter().flatten().any(|s| *s == Side::Periodic)
    }

    fn sides(&self) -> [[Side; 2]; 3] {
        let d = &self.domain;
        [[d.x_min, d.x_max], [d.y_min, d.y_max], [d.z_min, d.z_max]]
    }

    /// Every field in range, named where it is not.
    fn check(&self) -> Result<(), CaseError> {
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(field, v, "must be a positive number"))
            }
        };
        let d = &self.domain;
        for (axis, r) in [("x", d.x), ("y", d.y), ("z", d.z)] {
            if !(r[0].is_finite() && r[1].is_finite() && r[1] > r[0]) {
                return Err(invalid(
                    &format!("domain.{axis}"),
                    format!("{r:?}"),
                    "must be [min, max] with min < max",
                ));
            }
        }
        for (a, s) in self.sides().iter().enumerate() {
            if (s[0] == Side::Periodic) != (s[1] == Side::Periodic) {
                let ax = ["x", "y", "z"][a];
                return Err(invalid(
                    &format!("domain.{ax}_min"),
                    format!("{:?}", s[0]),
                    format!("both sides of {ax} must be periodic, or neither"),
                ));
            }
        }
        let f = &self.fluid;
        positive("fluid.rho0", f.rho0)?;
        positive("fluid.c0", f.c0)?;
        if !(f.nu.is_finite() && f.nu >= 0.0) {
            return Err(invalid("fluid.nu", f.nu, "must be 0 or positive"));
        }
        if f.gravity.iter().any(|g| !g.is_finite()) || f.gravity[0] != 0.0 || f.gravity[1] != 0.0 {
            return Err(invalid(
                "fluid.gravity",
                format!("{:?}", f.gravity),
                "must be [0, 0, g_z] (gravity along z; the hydrostatic start needs it)",
            ));
        }
        positive("particles.dx", self.particles.dx)?;
        positive("particles.h_over_dx", self.particles.h_over_dx)?;
        let t = &self.time;
        positive("time.t_end", t.t_end)?;
        positive("time.energy_interval", t.energy_interval)?;
        positive("time.snapshot_interval", t.snapshot_interval)?;
        if let Some(g) = t.gauge_interval {
            positive("time.gauge_interval", g)?;
        }
        positive("time.courant_acoustic", t.courant_acoustic)?;
        if let Some(ds) = &self.delta_sph
            && !(ds.delta.is_finite() && ds.delta >= 0.0)
        {
            return Err(invalid(
                "delta_sph.delta",
                ds.delta,
                "must be 0 or positive",
            ));
        }
        if self.regions.is_empty() {
            return Err(invalid(
                "regions",
                "[]",
                "a 3D case needs at least one [[regions]] box of water",
            ));
        }
        self.region_list()?;
        self.solid_list()?;
        if let Some(tk) = &self.tank {
            tk.motion(self.time.t_end)?;
            tk.planar(
                self.time.t_end,
                self.fluid.gravity[2].abs(),
                self.any_periodic(),
            )?;
            if let Some(r) = &tk.roll_rig {
                let width = self.domain.y[1] - self.domain.y[0];
                if (r.span - width).abs() > 1e-9 * width {
                    return Err(invalid(
                        "tank.roll_rig.span",
                        r.span,
                        format!(
                            "a 3D tank on a roll rig is its whole span: set it to the domain's \
                             y extent, {width}"
                        ),
                    ));
                }
            }
        }
        if let Some(pk) = &self.packing {
            for (field, v) in [
                ("packing.damping_time", pk.damping_time),
                ("packing.max_time", pk.max_time),
                ("packing.tolerance", Some(pk.tolerance)),
                ("packing.max_displacement", Some(pk.max_displacement)),
            ] {
                if let Some(v) = v {
                    positive(field, v)?;
                }
            }
        }
        let mut names = std::collections::BTreeSet::new();
        for (k, p) in self.probes.iter().enumerate() {
            if !names.insert(p.name.clone()) || p.name.is_empty() {
                return Err(invalid(
                    &format!("probes[{k}].name"),
                    &p.name,
                    "must be a name no other gauge has",
                ));
            }
            let kinds = [p.at.is_some(), p.patch.is_some(), p.height.is_some()];
            if kinds.iter().filter(|&&b| b).count() != 1 {
                return Err(invalid(
                    &format!("probes[{k}]"),
                    &p.name,
                    "needs exactly one of `at` = [x, y, z] (pressure), `patch` = [[x, y, z], \
                     [x, y, z]] (a wall patch's mean pressure) and `height` = [x, y] (water height)",
                ));
            }
            if let Some([a, b]) = p.patch {
                let flat = (0..3).filter(|&i| a[i] == b[i]).count();
                if flat != 1 || a.iter().chain(&b).any(|v| !v.is_finite()) {
                    return Err(invalid(
                        &format!("probes[{k}].patch"),
                        format!("{:?}", p.patch.unwrap_or_default()),
                        "must be two opposite corners of an axis-aligned rectangle (one \
                         coordinate the same at both)",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The regions' shapes and water tops, checked (their meshes read).
    fn region_list(&self) -> Result<Vec<(crate::boundary::walls_nd::Shape<3>, f64)>, CaseError> {
        let d = &self.domain;
        let (lo, hi) = ([d.x[0], d.y[0], d.z[0]], [d.x[1], d.y[1], d.z[1]]);
        (self.regions.iter().enumerate())
            .map(|(k, r)| r.shape(k, lo, hi))
            .collect()
    }

    /// The solids, checked (their meshes read).
    fn solid_list(&self) -> Result<Vec<crate::boundary::walls_nd::Solid<3>>, CaseError> {
        let d = &self.domain;
        let (lo, hi) = ([d.x[0], d.y[0], d.z[0]], [d.x[1], d.y[1], d.z[1]]);
        (self.solids.iter().enumerate())
            .map(|(k, s)| s.solid(k, lo, hi))
            .collect()
    }

    /// The scheme of the case (kernel, physics, box, walls and solids, δ-SPH, the tank's
    /// motion) with the structure's state at the start, without the fluid's particles: what a
    /// rank of a run over MPI builds, the particles coming from rank 0.
    pub fn scheme(&self) -> Result<(SchemeNd<3>, crate::particles::RigState), CaseError> {
        let d = &self.domain;
        let domain = Domain {
            lo: [d.x[0], d.y[0], d.z[0]],
            hi: [d.x[1], d.y[1], d.z[1]],
            sides: self.sides(),
        };
        let dx = self.particles.dx;
        let kernel = WendlandC2::new(self.particles.h_over_dx * dx, 3);
        for a in 0..3 {
            if domain.periodic(a) && domain.length(a) < 3.0 * kernel.support() {
                let ax = ["x", "y", "z"][a];
                return Err(invalid(
                    &format!("domain.{ax}"),
                    domain.length(a),
                    format!(
                        "a periodic axis must be at least 3 kernel supports long ({})",
                        3.0 * kernel.support()
                    ),
                ));
            }
        }
        let layers = WallsNd::<3>::layers_for(kernel.support(), dx);
        let mut walls = WallsNd::for_box(&domain, dx, layers);
        for s in self.solid_list()? {
            walls.add_solid(s, &domain, layers);
        }
        let f = &self.fluid;
        let (rho0, c0, g) = (f.rho0, f.c0, -f.gravity[2]);
        let motion = match &self.tank {
            Some(tk) => tk.motion(self.time.t_end)?.map(Arc::new),
            None => None,
        };
        let planar = match &self.tank {
            Some(tk) => tk.planar(self.time.t_end, g.abs(), self.any_periodic())?,
            None => None,
        };
        let rig0 = planar.as_ref().map_or(Default::default(), |p| p.1);
        let scheme = SchemeNd {
            motion,
            planar: planar.map(|p| Arc::new(p.0)),
            delta: self.delta_sph.as_ref().map_or(0.0, |d| d.delta),
            walls: (!walls.is_empty()).then(|| Arc::new(walls)),
            ..SchemeNd::new(kernel, Physics::new(rho0, c0, f.nu, f.gravity), domain)
        };
        Ok((scheme, rig0))
    }

    /// The scheme (dummy walls on the wall sides and the solids, δ-SPH as asked) and the water
    /// at rest: each region's lattice (spacing len/round(len/Δx) per axis) less the points in a
    /// solid, the compressible hydrostatic density below the region's top (docs/theory.md §8.1),
    /// masses ρ × the lattice cell.
    pub fn build(&self) -> Result<Setup3d, CaseError> {
        let (scheme, rig0) = self.scheme()?;
        let d = &self.domain;
        let dx = self.particles.dx;
        let f = &self.fluid;
        let (rho0, c0, g) = (f.rho0, f.c0, -f.gravity[2]);
        let mut state = State::<3> {
            pos: vec![],
            vel: vec![],
            rho: vec![],
            e: vec![],
            mass: vec![],
            id: vec![],
            t: 0.0,
            acc: Budget::default(),
            rig: rig0,
        };
        let walls = scheme.walls.as_deref();
        let mut push = |r: [f64; 3], top: f64, cell: f64| {
            if walls.is_some_and(|w| w.solid_at(r).is_some()) {
                return;
            }
            // p = ρ0 c0² (exp(g (top − z)/c0²) − 1): compressible hydrostatics (§8.1)
            let p = rho0 * c0 * c0 * ((g * (top - r[2]) / (c0 * c0)).exp() - 1.0);
            let rho = crate::physics::density(c0, rho0, p);
            state.id.push(state.pos.len() as u64);
            state.pos.push(r);
            state.vel.push([0.0; 3]);
            state.rho.push(rho);
            state.e.push(0.0);
            state.mass.push(rho * cell);
        };
        for (shape, top) in self.region_list()? {
            if let Shape::Cuboid { lo, hi } = shape {
                // a box on its own lattice, spacing len/round(len/Δx) per axis
                let len: [f64; 3] = std::array::from_fn(|a| hi[a] - lo[a]);
                let n = len.map(|l| ((l / dx).round() as usize).max(1));
                let step: [f64; 3] = std::array::from_fn(|a| len[a] / n[a] as f64);
                for i in 0..n[0] {
                    for j in 0..n[1] {
                        for k in 0..n[2] {
                            let r = [i, j, k].map(|q| q as f64 + 0.5);
                            let r: [f64; 3] = std::array::from_fn(|a| lo[a] + r[a] * step[a]);
                            push(r, top, step[0] * step[1] * step[2]);
                        }
                    }
                }
            } else {
                // a cylinder or a mesh on the domain's lattice, below the water's top
                for r in shape.lattice_inside(&scheme.domain, dx) {
                    if r[2] < top {
                        push(r, top, dx * dx * dx);
                    }
                }
            }
        }
        if state.len() > super::MAX_PARTICLES {
            return Err(invalid(
                "particles.dx",
                dx,
                format!(
                    "gives {} particles, more than {}",
                    state.len(),
                    super::MAX_PARTICLES
                ),
            ));
        }
        let gauges = self
            .probes
            .iter()
            .map(|p| match (p.at, p.patch, p.height) {
                (Some(at), _, _) => Gauge3d::Pressure {
                    name: p.name.clone(),
                    at,
                },
                (_, Some([a, b]), _) => Gauge3d::Patch {
                    name: p.name.clone(),
                    points: patch_points(a, b, 0.5 * kernel_h(self)),
                },
                (_, _, Some([x, y])) => Gauge3d::Height {
                    name: p.name.clone(),
                    x,
                    y,
                    floor: d.z[0],
                    top: d.z[1],
                },
                _ => unreachable!("checked"),
            })
            .collect();
        Ok(Setup3d {
            scheme,
            state,
            dx,
            gauges,
        })
    }
}
