//! The paper's matrix of standing-wave runs (Re × ε at one resolution), each in its own directory,
//! with resume: a run whose directory holds a completed result for the same resolved case is
//! skipped; an interrupted or changed one is run again from the start.

use super::{RecordError, execute_in, record_once};
use crate::analytic::InitKind;
use crate::apps::standing_wave::StandingWave;
use crate::case::{Case, CaseError};
use crate::records::Summary;
use crate::run::{Observer, RunConfig, RunError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The file that records a matrix in its sweep directory.
pub const MATRIX_FILE: &str = "sweep.toml";

fn default_re() -> Vec<f64> {
    vec![125.0, 250.0, 500.0, 1000.0, 2000.0]
}
fn default_eps() -> Vec<f64> {
    vec![0.1, 0.2, 0.3, 0.4]
}
fn default_init() -> InitKind {
    InitKind::NormalMode
}
fn default_snapshot_every() -> f64 {
    0.25
}

/// A matrix of standing-wave runs (`sweep.toml`; also the format of `--matrix FILE`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Matrix {
    #[serde(default = "default_re")]
    pub re: Vec<f64>,
    #[serde(default = "default_eps")]
    pub eps: Vec<f64>,
    /// H/Δx.
    pub resolution: usize,
    #[serde(default = "default_init")]
    pub init: InitKind,
    /// End time in T_lin for every run (default: the paper's t_f of each Re).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t_end: Option<f64>,
    /// Snapshot interval in T_lin.
    #[serde(default = "default_snapshot_every")]
    pub snapshot_every: f64,
}

impl Matrix {
    pub fn paper(resolution: usize) -> Self {
        Self {
            re: default_re(),
            eps: default_eps(),
            resolution,
            init: default_init(),
            t_end: None,
            snapshot_every: default_snapshot_every(),
        }
    }
}

/// One run of the matrix.
#[derive(Debug, Clone)]
pub struct RunSpec {
    pub index: usize,
    pub re: f64,
    pub eps: f64,
    pub dir: PathBuf,
    pub case: Case,
}

/// Directory name of a run.
pub fn run_name(re: f64, eps: f64) -> String {
    format!("Re{re}-eps{eps}")
}

/// The runs of `m` under `root`, in order Re-major (index = position in this list).
pub fn runs(m: &Matrix, root: &Path) -> Result<Vec<RunSpec>, CaseError> {
    if m.re.is_empty() || m.eps.is_empty() {
        return Err(CaseError::Invalid {
            field: "re/eps".into(),
            value: format!("{:?} × {:?}", m.re, m.eps),
            why: "the matrix is empty".into(),
        });
    }
    for (key, v) in [("re", &m.re), ("eps", &m.eps)] {
        if let Some((k, x)) = v.iter().enumerate().find(|(k, x)| v[..*k].contains(x)) {
            // two entries would be two runs of one directory
            return Err(CaseError::Invalid {
                field: key.into(),
                value: format!("{v:?}"),
                why: format!(
                    "entry {k} ({x}) repeats an earlier one: every run needs its own directory"
                ),
            });
        }
    }
    let mut out = Vec::new();
    for &re in &m.re {
        for &eps in &m.eps {
            let mut sw = StandingWave::new(re, eps, m.resolution);
            sw.init = m.init;
            sw.t_end_over_t_lin = m.t_end;
            sw.snapshot_every_t_lin = m.snapshot_every;
            let case = sw.case()?;
            out.push(RunSpec {
                index: out.len(),
                re,
                eps,
                dir: root.join(run_name(re, eps)),
                case,
            });
        }
    }
    Ok(out)
}

/// State of a run's directory.
pub fn state(spec: &RunSpec) -> super::RunState {
    super::state_of(&spec.dir, &spec.case)
}

/// Run `spec` unless it is completed; returns None when skipped.
///
/// An incomplete run of the same case with a usable checkpoint (same case, same options) is
/// resumed from it; any other incomplete or changed run is restarted from scratch. `template`
/// gives the snapshot, checkpoint and interruption settings (its `out_dir` is ignored).
pub fn execute(
    spec: &RunSpec,
    template: &RunConfig,
    obs: &mut dyn Observer,
) -> Result<Option<Summary>, RunError> {
    let cfg = RunConfig {
        decomposition: true,
        ..template.clone()
    };
    execute_in(&spec.dir, &spec.case, &cfg, obs)
}

/// Write the matrix as `root/sweep.toml`, or check that it is the one recorded there (several
/// processes may run one matrix, `--only`); a different matrix is refused, so that the report
/// never mixes two. The read and the write are done under the root's lock.
pub fn write_matrix(m: &Matrix, root: &Path) -> Result<(), RecordError> {
    record_once(root, MATRIX_FILE, m, "matrix", "sweep", |old| {
        format!(
            "re {:?}, eps {:?}, resolution {}",
            old.re, old.eps, old.resolution
        )
    })
}
