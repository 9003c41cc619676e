//! What the driver writes besides the energy rows: checkpoints, the decomposition's sample at
//! a row, snapshots (with the static walls block of snapshots.pvd).

use super::Driver;
use crate::boundary::WallModel;
use crate::case::Setup;
use crate::diagnostics::dissipation::{Convention, Dec, DissipationPowers};
use crate::output::snapshot::write_snapshot;
use crate::particles::State;
use crate::run::book::Saved;
use crate::run::{CHECKPOINT, RunError, io_err};
use std::path::{Path, PathBuf};

/// The static blocks of snapshots.pvd: the dummy wall particles, where the case has them.
fn walls_entry(setup: &Setup) -> Vec<String> {
    match setup.scheme.walls() {
        WallModel::Dummy(w) if !w.is_empty() => {
            vec![format!("snapshots/{}", crate::output::snapshot::WALLS_FILE)]
        }
        _ => Vec::new(),
    }
}

/// Write snapshots/walls.vtu (the dummy wall particles, which never move) and say what
/// snapshots.pvd lists beside the particles.
pub(super) fn write_walls_file(dir: &Path, setup: &Setup) -> Result<Vec<String>, RunError> {
    if let WallModel::Dummy(w) = setup.scheme.walls()
        && !w.is_empty()
    {
        let path = dir
            .join("snapshots")
            .join(crate::output::snapshot::WALLS_FILE);
        crate::output::snapshot::write_walls(&path, w).map_err(io_err(&path))?;
    }
    Ok(walls_entry(setup))
}

impl Driver<'_> {
    /// Write `state` with the current bookkeeping as the checkpoint.
    pub(super) fn write_checkpoint(&self, state: &State) -> Result<PathBuf, RunError> {
        let mut book = self.book.clone();
        book.wall += self.started.elapsed().as_secs_f64();
        book.csv_bytes = self.csv.bytes();
        book.probe_bytes = self.gauges.bytes();
        let saved = Saved {
            case_text: self.case.to_toml(),
            snapshots: self.cfg.snapshots,
            decomposition: self.cfg.decomposition,
            state: state.clone(),
            book,
        };
        let path = self.dir().join(CHECKPOINT);
        saved.write(&path).map_err(io_err(&path))?;
        Ok(path)
    }

    /// The diagnostics of the current state (their fields kept for a snapshot at this time).
    fn diagnose(&mut self) -> Result<DissipationPowers, RunError> {
        let (steps, t) = (self.book.steps, self.state.t);
        let d = self
            .diag
            .evaluate(&self.setup.scheme, &self.state, Convention::Standard)
            .map_err(|source| RunError::Neighbours {
                step: steps,
                t,
                source,
            })?;
        self.diag_t = t;
        Ok(d)
    }

    /// The decomposition's sample at an energy row (None without the decomposition).
    pub(super) fn sample(&mut self) -> Result<Option<Dec>, RunError> {
        if !self.cfg.decomposition {
            return Ok(None);
        }
        let d = self.diagnose()?;
        Ok(Some(self.book.integrals.push(self.state.t, d)))
    }

    pub(super) fn snapshot(&mut self, k: u64) -> Result<(), RunError> {
        if !self.cfg.snapshots {
            return Ok(());
        }
        if self.cfg.decomposition && self.diag_t != self.state.t {
            self.diagnose()?;
        }
        let name = format!("snap_{k:06}.vtu");
        let path = self.dir().join("snapshots").join(&name);
        let s = &self.setup.scheme;
        // each particle's share of the scheme's P_{D+B} (IV.28 and the wall term, §3.2), beside
        // the diagnostics' continuum p_db_q
        let p_db: Option<Vec<f64>> = if self.cfg.decomposition {
            let st = &self.state;
            s.rhs_in_frame(
                &mut self.snap_ws,
                &st.pos,
                &st.vel,
                &st.rho,
                &st.mass,
                s.wall_frame(st.t, st.rig),
            )
            .map_err(|source| RunError::Neighbours {
                step: self.book.steps,
                t: st.t,
                source,
            })?;
            Some(
                (0..st.len())
                    .map(|i| {
                        let r = self.snap_ws.rate(i);
                        r.p_db_fluid + r.p_visc_wall
                    })
                    .collect(),
            )
        } else {
            None
        };
        let diag = self
            .cfg
            .decomposition
            .then(|| (&self.diag.fields, p_db.as_deref().unwrap_or(&[])));
        write_snapshot(&path, &s.domain, &s.physics, &self.state, diag).map_err(io_err(&path))?;
        self.book
            .pvd
            .push(self.state.t, format!("snapshots/{name}"));
        let pvd_path = self.dir().join("snapshots.pvd");
        let statics = walls_entry(&self.setup);
        self.book
            .pvd
            .write(&pvd_path, &statics)
            .map_err(io_err(&pvd_path))
    }
}
