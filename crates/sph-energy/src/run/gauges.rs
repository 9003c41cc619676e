//! The run's gauge series, probes.csv: opened with the run (or cut back to the checkpoint on
//! resume) and written at every energy row, or at `time.probe_interval` (docs/theory.md §7.1).

use super::{RunError, io_err};
use crate::case::Case;
use crate::diagnostics::probes::{self, Probe};
use crate::neighbours::CellList;
use crate::output::{CsvSeries, format_f64};
use crate::particles::State;
use crate::scheme::Scheme;
use std::path::{Path, PathBuf};

/// The gauges' time series in the run directory.
pub const PROBES: &str = "probes.csv";

/// The gauges of a run, their open series and the cell list they read through (nothing for a
/// case without `[[probes]]`).
pub(super) struct Gauges {
    probes: Vec<Probe>,
    series: Option<(CsvSeries, PathBuf)>,
    cells: CellList,
}

impl Gauges {
    /// probes.csv of `case` in `dir`: a new file, or, with `resume_bytes`, the checkpoint's
    /// length of the existing one.
    pub(super) fn open(
        case: &Case,
        dir: &Path,
        resume_bytes: Option<u64>,
    ) -> Result<Self, RunError> {
        let probes = case.probes();
        let series = if probes.is_empty() {
            None
        } else {
            let path = dir.join(PROBES);
            let header: Vec<String> = std::iter::once("t".to_string())
                .chain(probes.iter().flat_map(Probe::columns))
                .collect();
            let h: Vec<&str> = header.iter().map(String::as_str).collect();
            let csv = match resume_bytes {
                None => CsvSeries::create(&path, &h),
                Some(bytes) => CsvSeries::resume(&path, &h, bytes),
            }
            .map_err(io_err(&path))?;
            Some((csv, path))
        };
        Ok(Self {
            probes,
            series,
            cells: CellList::default(),
        })
    }

    /// Bytes of probes.csv so far (0 without gauges), for the checkpoint.
    pub(super) fn bytes(&self) -> u64 {
        self.series.as_ref().map_or(0, |(csv, _)| csv.bytes())
    }

    /// A row: what every gauge reads in `state` (step `step`, for an error's message).
    pub(super) fn row(
        &mut self,
        scheme: &Scheme,
        state: &State,
        step: u64,
    ) -> Result<(), RunError> {
        let Some((out, path)) = self.series.as_mut() else {
            return Ok(());
        };
        let t = state.t;
        self.cells
            .build(&state.pos, &scheme.domain, scheme.kernel.support())
            .map_err(|source| RunError::Neighbours { step, t, source })?;
        let ph = scheme.physics;
        let readings = probes::read(
            &self.probes,
            state,
            |rho| ph.pressure(rho),
            scheme.apparent_gravity(t, state.rig),
            &scheme.kernel,
            &self.cells,
        );
        let mut cells = vec![format_f64(t)];
        for (pr, r) in self.probes.iter().zip(&readings) {
            cells.extend(r.values(pr.is_point).into_iter().map(format_f64));
        }
        out.row(&cells).map_err(io_err(path))
    }
}
