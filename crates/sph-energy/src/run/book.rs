//! The run's books: everything besides the particles that a checkpoint holds to continue bit
//! for bit (counters, maxima, the pending energy row, the decomposition's running integrals, the
//! snapshot list, the length of energy.csv), and the checkpoint payload that carries them,
//! encoded with postcard (every f64 as its bit pattern) inside the versioned, CRC-checked
//! container of [`crate::output::checkpoint`].

use super::RunError;
use super::health::Monitors;
use crate::diagnostics::dissipation::{Dec, DecompositionIntegrals};
use crate::diagnostics::energy::{Energies, EnergyScale};
use crate::output::Collection;
use crate::output::checkpoint::{self, CheckpointError};
use crate::particles::State;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// An energy row waiting for the powers of the next step's first stage (evaluated at its time).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(super) struct Pending {
    pub(super) e: Energies,
    pub(super) m: Monitors,
    pub(super) d: Option<Dec>,
}

/// Everything of a run besides the particles that a checkpoint holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Book {
    pub(super) steps: u64,
    pub(super) rhs_evals: u64,
    pub(super) pairs: u64,
    pub(super) max_res: f64,
    pub(super) max_res_i: f64,
    pub(super) max_mach: f64,
    pub(super) max_rho_dev: f64,
    pub(super) min_dt: f64,
    pub(super) max_dt: f64,
    /// Index of the next energy row and of the next snapshot.
    pub(super) k_e: u64,
    pub(super) k_s: u64,
    pub(super) pending: Option<Pending>,
    pub(super) last: Energies,
    /// The energy that normalises the residuals.
    pub(super) scale: EnergyScale,
    pub(super) last_dec: Option<Dec>,
    pub(super) integrals: DecompositionIntegrals,
    pub(super) pvd: Collection,
    /// Length of energy.csv (all rows flushed).
    pub(super) csv_bytes: u64,
    /// Length of probes.csv (0 without gauges).
    pub(super) probe_bytes: u64,
    /// Wall seconds spent before this process (earlier sessions of a resumed run).
    pub(super) wall: f64,
    pub(super) warnings: Vec<String>,
    /// Whether each health check has warned (see `health::Check`).
    pub(super) warned: [bool; super::health::CHECKS],
}

impl Default for Book {
    fn default() -> Self {
        Self {
            steps: 0,
            rhs_evals: 0,
            pairs: 0,
            max_res: 0.0,
            max_res_i: 0.0,
            max_mach: 0.0,
            max_rho_dev: 0.0,
            min_dt: f64::INFINITY,
            max_dt: 0.0,
            k_e: 1,
            k_s: 1,
            pending: None,
            last: Energies::default(),
            scale: EnergyScale::default(),
            last_dec: None,
            integrals: DecompositionIntegrals::default(),
            pvd: Collection::default(),
            csv_bytes: 0,
            probe_bytes: 0,
            wall: 0.0,
            warnings: Vec::new(),
            warned: [false; super::health::CHECKS],
        }
    }
}

/// The payload of a checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Saved {
    /// The resolved case (TOML) the run was started with.
    pub(super) case_text: String,
    pub(super) snapshots: bool,
    pub(super) decomposition: bool,
    pub(super) state: State,
    pub(super) book: Book,
}

impl Saved {
    /// Write the checkpoint file at `path` (atomically).
    pub(super) fn write(&self, path: &Path) -> std::io::Result<()> {
        let payload = postcard::to_allocvec(self).map_err(std::io::Error::other)?;
        checkpoint::write(path, &payload)
    }

    /// Read and check the checkpoint file at `path`.
    pub(super) fn read(path: &Path) -> Result<Self, RunError> {
        let payload = checkpoint::read(path)?;
        let malformed = |what: String| {
            RunError::Checkpoint(CheckpointError::Malformed {
                path: path.display().to_string(),
                what,
            })
        };
        let (saved, rest): (Saved, &[u8]) =
            postcard::take_from_bytes(&payload).map_err(|e| malformed(e.to_string()))?;
        if !rest.is_empty() {
            return Err(malformed(format!("{} bytes left over", rest.len())));
        }
        let n = saved.state.len();
        let s = &saved.state;
        if [
            s.vel.len(),
            s.rho.len(),
            s.e.len(),
            s.mass.len(),
            s.id.len(),
        ]
        .iter()
        .any(|&l| l != n)
        {
            return Err(malformed("particle arrays of different lengths".into()));
        }
        Ok(saved)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Saved {
        let mut book = Book {
            steps: 7,
            ..Book::default()
        };
        book.pvd.push(0.5, "snapshots/snap_000001.vtu".into());
        book.warnings.push("a warning".into());
        book.integrals.omega.push(0.1, -2.5);
        Saved {
            case_text: "name = \"x\"".into(),
            snapshots: true,
            decomposition: false,
            state: State {
                pos: vec![[0.1, -0.2], [f64::MIN_POSITIVE, 1e300]],
                vel: vec![[1.0 / 3.0, -0.0], [2.0, f64::NAN]],
                rho: vec![1.001, 0.999],
                e: vec![0.0, 1e-17],
                mass: vec![1e-4, 1e-4],
                id: vec![7, 3],
                t: 0.123456789,
                acc: crate::ledger::Budget {
                    db: -0.5,
                    visc_wall: -0.1,
                    wall: 1e-9,
                    c: 0.25,
                    delta: -3e-3,
                    ext: 0.5e-3,
                    tank: -2e-3,
                    rig: 1e-5,
                    sgs: -7e-4,
                    faces: -3e-4,
                },
                rig: crate::particles::RigState {
                    x: 0.1,
                    v: -0.0,
                    a: 0.25,
                },
            },
            book,
        }
    }

    /// Every f64 comes back with its bit pattern (−0, NaN, subnormal limits), and every
    /// truncation of the payload is an error, never a panic.
    #[test]
    fn payload_round_trips_bit_for_bit_and_truncations_are_errors() {
        let dir = std::env::temp_dir().join(format!("sph-energy-book-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("checkpoint.bin");
        let s = sample();
        s.write(&path).unwrap();
        let back = Saved::read(&path).unwrap();
        let bits = |x: &Saved| -> Vec<u64> {
            let st = &x.state;
            st.pos
                .iter()
                .chain(&st.vel)
                .flatten()
                .chain(&st.rho)
                .chain(&st.e)
                .map(|v| v.to_bits())
                .collect()
        };
        assert_eq!(bits(&back), bits(&s));
        assert_eq!(back.book, s.book);
        assert_eq!(back.case_text, s.case_text);
        let payload = postcard::to_allocvec(&s).unwrap();
        for cut in (0..payload.len()).step_by(7) {
            checkpoint::write(&path, &payload[..cut]).unwrap();
            assert!(Saved::read(&path).is_err(), "cut at {cut}");
        }
        let _ = std::fs::remove_dir_all(dir);
    }
}
