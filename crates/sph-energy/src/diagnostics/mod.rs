//! Diagnostics: they read the state and never change it.
//!
//! - [`energy`]: the exact energy budget (E_K, ΔE_P, ΔE_C, E_I, the accumulated powers and the
//!   closure residuals of eq. IV.32–IV.33);
//! - [`mls`]: first-order MLS velocity gradients (eq. IV.35);
//! - [`free_surface`]: the free-surface detector of Marrone et al. (2010);
//! - [`dissipation`]: the decomposition of the dissipation into the enstrophy and free-surface
//!   terms (eq. IV.36–IV.37), evaluated by [`Diagnostics`] (`pass`) through the vectorised sums of `mls_sums`;
//! - [`probes`]: pressure and velocity gauges (`[[probes]]`, probes.csv).

pub mod dissipation;
pub mod energy;
pub mod enstrophy_nd;
pub mod free_surface;
pub mod free_surface_nd;
pub mod gauges_nd;
pub mod mls;
pub mod mls_quadratic;
mod mls_sums;
mod pass;
pub mod probes;

pub use pass::Diagnostics;
