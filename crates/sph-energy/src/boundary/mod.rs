//! The wall models (docs/theory.md §3) of the box and its solids, over the geometry of
//! [`crate::domain`]. The models live in submodules: [`mirror`], mirrored ghost
//! particles for the flat walls of the box (the paper's); [`dummy`], fixed wall particles with
//! extrapolated pressure for walls that the flow hits, the box's and polygonal solids'
//! ([`crate::domain::geometry`]); [`conserving`], the dummy particles' pressure pair whose work
//! is exchanged with an energy the walls hold. A new wall model is a submodule that fills
//! [`Ghosts`] and a variant of [`WallModel`].

pub mod conserving;
pub mod contact;
pub mod dummy;
pub mod dummy_lanes;
pub mod mesh;
pub mod mirror;
pub mod solids_nd;
pub mod walls_nd;

use std::sync::Arc;

use crate::domain::Wall;
use crate::motion::ApparentGravity;
pub use crate::particles::{DIM, Vec2};

/// Ghost particles of one right-hand-side evaluation (structure of arrays).
#[derive(Debug, Default, Clone)]
pub struct Ghosts {
    pub pos: Vec<Vec2>,
    /// Free-slip mirror velocity (continuity and pressure terms).
    pub vel_mirror: Vec<Vec2>,
    /// Velocity seen by the viscous term (no-slip: -u; free-slip: mirror).
    pub vel_viscous: Vec<Vec2>,
    pub rho: Vec<f64>,
    pub p: Vec<f64>,
    pub mass: Vec<f64>,
    /// Index of the fluid particle each ghost mirrors.
    pub parent: Vec<usize>,
    /// With plates: each ghost's face tag ([`super::dummy::DummyWalls::face`]); empty else.
    pub face: Vec<u32>,
}

impl Ghosts {
    pub fn clear(&mut self) {
        self.pos.clear();
        self.vel_mirror.clear();
        self.vel_viscous.clear();
        self.rho.clear();
        self.p.clear();
        self.mass.clear();
        self.parent.clear();
        self.face.clear();
    }

    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
}

/// Inputs of the ghost construction: the kernel support and the state equation's constants,
/// which do not change during a run, and the gravity the fluid feels at the walls, which does in
/// a moving tank.
#[derive(Debug, Clone, Copy)]
pub struct GhostParams {
    pub support: f64,
    pub rho0: f64,
    pub c0: f64,
    pub gravity: ApparentGravity,
}

/// The wall model of a scheme.
#[derive(Debug, Clone, PartialEq)]
pub enum WallModel {
    /// Mirrored ghosts of the box's walls (docs/theory.md §3.2).
    Mirror(Vec<Wall>),
    /// Fixed dummy particles (docs/theory.md §3.3), shared between clones of the scheme.
    Dummy(Arc<dummy::DummyWalls>),
}

impl WallModel {
    /// The model's name as in a case file.
    pub fn name(&self) -> &'static str {
        match self {
            WallModel::Mirror(_) => "mirror",
            WallModel::Dummy(_) => "dummy",
        }
    }
}
