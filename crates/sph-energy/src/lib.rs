//! sph-energy: weakly-compressible SPH (paper eq. IV.24) for viscous free-surface flows with a
//! verified energy decomposition.
//!
//! Data flow: case file ([`cases`]) → initial particles → time integrator ([`integrator`], calling
//! [`scheme`] over [`neighbours`] and [`boundary`]) → diagnostics ([`energy`]) → writers
//! ([`output`]). [`run`] drives the loop.

// Index loops over the components of small tensors read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod analyse;
pub mod analytic;
pub mod apps;
pub mod bench;
pub mod boundary;
pub mod case;
pub mod comm;
pub mod diagnostics;
pub mod domain;
pub mod exact;
pub mod integrator;
pub mod kernel;
pub mod lanes;
pub mod ledger;
pub mod motion;
pub mod neighbours;
pub mod output;
pub mod packing;
pub mod parallel;
pub mod particles;
pub mod physics;
pub mod records;
pub mod resources;
pub mod run;
pub mod scheme;
pub mod study;
#[cfg(test)]
mod test_util;
pub mod text;
