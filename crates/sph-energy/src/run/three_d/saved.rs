//! A 3D run's checkpoint payload (its books and state, in the versioned, CRC-checked container
//! of [`crate::output::checkpoint`]) and the packing before t = 0.

use super::super::RunError;
use super::Run3d;
use super::rows::Enstrophy;
use crate::diagnostics::energy::{Energies, EnergyScale};
use crate::integrator::TimeStepControl;
use crate::output::Collection as Pvd;
use crate::output::checkpoint::{self, CheckpointError};
use crate::packing::{self, Settling};
use crate::particles::State;
use crate::scheme::nd::SchemeNd;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Everything of a run besides the particles that a checkpoint holds to go on bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Book3d {
    pub(super) steps: u64,
    pub(super) pairs: u64,
    /// Times of the next energy row, gauge row and snapshot.
    pub(super) next_e: f64,
    pub(super) next_g: f64,
    pub(super) next_s: f64,
    pub(super) max_res: f64,
    pub(super) max_res_i: f64,
    /// The lab-frame closure's largest |residual| (a moving tank; 0 otherwise).
    pub(super) max_res_lab: f64,
    pub(super) dec: Enstrophy,
    pub(super) scale: EnergyScale,
    /// The last energy row's energies.
    pub(super) last: Energies,
    pub(super) pvd: Pvd,
    /// Lengths of energy.csv and gauges.csv (every row flushed).
    pub(super) energy_bytes: u64,
    pub(super) gauge_bytes: u64,
    /// Wall seconds of the sessions before this one.
    pub(super) wall: f64,
    pub(super) packing: Option<packing::PackingReport>,
}

/// The layout of [`Saved3d`]; raise it whenever the payload changes.
pub(super) const LAYOUT: u32 = 3;

/// The checkpoint's payload.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct Saved3d {
    /// [`LAYOUT`] of the build that wrote it.
    pub(super) layout: u32,
    /// case.toml as the run wrote it.
    pub(super) case_text: String,
    pub(super) spec: Run3d,
    pub(super) book: Book3d,
    pub(super) state: State<3>,
    /// The packed start (the budget's origin), where the run was packed.
    pub(super) start: Option<State<3>>,
}

impl Saved3d {
    pub(super) fn read(path: &Path) -> Result<Self, RunError> {
        let bytes = checkpoint::read(path)?;
        let bad = |what: String| {
            RunError::Checkpoint(CheckpointError::Malformed {
                path: path.display().to_string(),
                what,
            })
        };
        // the layout first, so that an older build's file is named as such
        let (layout, _) = postcard::take_from_bytes::<u32>(&bytes)
            .map_err(|e| bad(format!("not a 3D run's checkpoint ({e})")))?;
        if layout != LAYOUT {
            return Err(bad(format!(
                "a 3D checkpoint of layout {layout}; this build reads layout {LAYOUT} (resume \
                 it with the sph-energy version that wrote it)"
            )));
        }
        postcard::from_bytes(&bytes).map_err(|e| bad(format!("not a 3D run's checkpoint ({e})")))
    }
}

/// Settle the water under gravity before t = 0 as `spec` says (docs/theory.md §4.4; its
/// defaults those of a 2D case's `[packing]`).
pub(super) fn pack(
    scheme: &SchemeNd<3>,
    ctl: &TimeStepControl,
    start: &State<3>,
    dx: f64,
    spec: &crate::case::PackingSpec,
    progress: &mut dyn FnMut(&str),
) -> Result<(State<3>, packing::PackingReport), RunError> {
    // the water's depth: its extent along gravity
    let zs = start.pos.iter().map(|r| r[2]);
    let depth =
        zs.clone().fold(f64::NEG_INFINITY, f64::max) - zs.fold(f64::INFINITY, f64::min) + dx;
    let gn = -scheme.physics.gravity[2];
    let t_g = (depth / gn).sqrt();
    let m: f64 = start.mass.iter().sum();
    let s = Settling {
        damping_time: spec.damping_time.unwrap_or(0.5 * t_g),
        max_time: spec.max_time.unwrap_or(40.0 * t_g),
        tolerance: spec.tolerance,
        energy_scale: m * gn * depth,
        max_displacement: spec.max_displacement,
    };
    packing::settle_nd(scheme, ctl, start, &s, dx, &mut |t, tm, ratio| {
        progress(&format!(
            "settling: {t:.3} of {tm:.3} s, E_K/(M g D) = {ratio:.2e}"
        ))
    })
    .map_err(|source| RunError::Neighbours {
        step: 0,
        t: 0.0,
        source,
    })
}
