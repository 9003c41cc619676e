//! What a 3D run is asked (how long, what to write, checkpoints, the ranks' balance) and what
//! it ends with (summary.json).

use crate::case::three_d::Case3d;
use crate::diagnostics::energy::Energies;
use crate::integrator::dist::DecompositionReport;
use crate::packing;
use crate::run::CheckpointEvery;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// How long to run and what to write.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Run3d {
    pub t_end: f64,
    pub energy_interval: f64,
    pub gauge_interval: f64,
    pub snapshot_interval: f64,
    /// The acoustic Courant number C_a (docs/theory.md §4.3).
    pub courant_acoustic: f64,
    /// Settle the water under gravity before t = 0 (docs/theory.md §4.4, a case file's
    /// `[packing]`); off by default (a column's free side has no door to settle against).
    pub packing: Option<crate::case::PackingSpec>,
}

impl Default for Run3d {
    fn default() -> Self {
        Self {
            t_end: 6.0,
            energy_interval: 0.01,
            gauge_interval: 0.001,
            snapshot_interval: 0.1,
            courant_acoustic: 1.0,
            packing: None,
        }
    }
}

/// What the run ended with (summary.json).
#[derive(Debug, Clone, Serialize)]
pub struct Summary3d {
    pub particles: usize,
    pub wall_particles: usize,
    pub dx: f64,
    pub h: f64,
    pub c0: f64,
    pub delta: f64,
    pub steps: u64,
    /// Wall seconds over every session of the run (a resumed run adds its own).
    pub wall_seconds: f64,
    /// Ordered (particle, neighbour) pairs inside the support over every evaluation (fluid and
    /// wall neighbours), and their rate over the run's wall time (gauges and rows included).
    pub pairs: u64,
    pub pairs_per_second: f64,
    /// The resident memory's peak (bytes; 0 where the system does not say).
    pub peak_memory: u64,
    pub packing: Option<packing::PackingReport>,
    /// The energies at the end (ΔE_X of every ledger term in `budget`).
    pub end: Energies,
    /// The largest |residual| of the closures (IV.33 mechanical, IV.32 internal) over the run.
    pub max_residual: f64,
    pub max_residual_internal: f64,
    /// A moving tank's lab-frame closure, its largest |residual| (0 for a fixed tank).
    pub max_residual_lab: f64,
    /// A run over the ranks of a domain decomposition: their count, the imbalance, the halo and
    /// the communication time (absent for one process).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ranks: Option<DecompositionReport>,
}

impl Run3d {
    /// The run a case file's `[time]` table asks for; `snapshots` off writes none.
    pub fn from_case(case: &Case3d, snapshots: bool) -> Self {
        let t = &case.time;
        Self {
            t_end: t.t_end,
            energy_interval: t.energy_interval,
            gauge_interval: t.gauge_interval.unwrap_or(t.energy_interval),
            snapshot_interval: if snapshots {
                t.snapshot_interval
            } else {
                f64::INFINITY
            },
            courant_acoustic: t.courant_acoustic,
            packing: case.packing,
        }
    }
}

/// Checkpoints and interruption: when to write `checkpoint.bin`, and the flag (set by a signal
/// handler) that stops the run at the end of a step with one.
#[derive(Debug, Clone, Default)]
pub struct Options3d {
    /// Replace an earlier run's files in the directory (a fresh run only).
    pub force: bool,
    pub checkpoint_every: Option<CheckpointEvery>,
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Over ranks: cut the slabs again when the largest rank's particles exceed the mean by
    /// this fraction (default [`crate::integrator::dist::DEFAULT_IMBALANCE`]).
    pub imbalance: Option<f64>,
}
