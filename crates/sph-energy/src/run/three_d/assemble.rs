//! Putting a 3D run together, the same for a fresh and a resumed one: its parts, its CSV
//! series created or reopened, and the driver with its control and budget origin.

use super::super::RunError;
use super::saved::Book3d;
use super::{Driver3d, Options3d, Run3d, io, rows};
use crate::case::three_d::Gauge3d;
use crate::diagnostics::energy::EnergyOrigin;
use crate::neighbours::CellList;
use crate::output::CsvSeries;
use crate::particles::State;
use crate::run::dir::DirLock;
use crate::scheme::nd::SchemeNd;
use std::path::Path;
use std::time::Instant;

/// What a run is made of besides its state, books, files and lock.
pub(super) struct Parts {
    pub(super) case_text: String,
    pub(super) spec: Run3d,
    pub(super) scheme: SchemeNd<3>,
    pub(super) gauge_list: Vec<Gauge3d>,
    pub(super) dx: f64,
    /// The packed start (the budget's origin), where the run was packed.
    pub(super) start: Option<State<3>>,
}

/// energy.csv and gauges.csv in `dir`: created, or reopened at the lengths `book` recorded.
pub(super) fn open_series(
    dir: &Path,
    scheme: &SchemeNd<3>,
    gauges: &[Gauge3d],
    book: Option<&Book3d>,
) -> Result<(CsvSeries, CsvSeries), RunError> {
    let (moving, rig) = rows::groups(scheme);
    let eh = rows::energy_header(moving, rig);
    let gh = rows::gauge_header(gauges);
    let ghr: Vec<&str> = gh.iter().map(|s| s.as_str()).collect();
    let open = |name: &str, head: &[&str], bytes: Option<u64>| {
        let path = dir.join(name);
        match bytes {
            None => CsvSeries::create(&path, head),
            Some(b) => CsvSeries::resume(&path, head, b),
        }
        .map_err(io(&path))
    };
    Ok((
        open("energy.csv", &eh, book.map(|b| b.energy_bytes))?,
        open("gauges.csv", &ghr, book.map(|b| b.gauge_bytes))?,
    ))
}

impl<'a> Driver3d<'a> {
    /// The driver of `parts` at `state`: the time-step control, the budget's origin (of
    /// `origin`, the t = 0 state: the packed start or the case's lattice, rebuilt exactly on
    /// resume) and the next checkpoint's time.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn assemble(
        out: &Path,
        opts: &'a Options3d,
        parts: Parts,
        origin: &State<3>,
        state: State<3>,
        (energy, gauges): (CsvSeries, CsvSeries),
        book: Book3d,
        lock: DirLock,
        engine: super::engine::Engine<'a>,
    ) -> Self {
        let Parts {
            case_text,
            spec,
            scheme,
            gauge_list,
            dx,
            start,
        } = parts;
        let ctl = super::engine::control(&scheme, &spec);
        let e_m0_lab = rows::lab_energies(&scheme, origin).map_or(0.0, |l| l.1);
        let mut d = Driver3d {
            out: out.to_path_buf(),
            opts,
            case_text,
            spec,
            kernel: scheme.kernel,
            origin: EnergyOrigin::new(origin, &scheme.physics),
            scheme,
            gauge_list,
            ctl,
            dx,
            e_m0_lab,
            start,
            state,
            energy,
            gauges,
            cells: CellList::default(),
            cloud: CellList::default(),
            engine,
            book,
            started: Instant::now(),
            last_checkpoint: Instant::now(),
            next_checkpoint_t: f64::INFINITY,
            _lock: lock,
        };
        d.next_checkpoint_t = d.next_checkpoint_after(d.state.t);
        d
    }
}
