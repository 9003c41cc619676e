//! Many runs of one case family, each in its own directory, with resume: a run whose directory
//! holds a completed result for the same resolved case is skipped; an interrupted one with a
//! usable checkpoint is resumed; a changed one is run again from the start. [`matrix`] is the
//! paper's standing-wave matrix (Re × ε), [`vary`] a parameter study of any case file. Each
//! records what it runs in its directory ([`record_once`]), so that a report never mixes two.

pub mod matrix;
pub mod vary;

pub use vary::{
    STUDY_FILE, Study, StudyError, StudyRun, Vary, read_study, run_name, state, with_key,
    write_study,
};

use crate::case::Case;
use crate::records::Summary;
use crate::run::{Observer, RunConfig, RunError, run};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::Path;

/// What a run's directory holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunState {
    /// A completed result for the same resolved case: skipped.
    Completed,
    /// A completed result of a different case: run again.
    Changed,
    /// Started but not completed (interrupted): run again.
    Incomplete,
    /// Not started.
    Missing,
}

/// State of the run directory `dir` meant to hold a run of `case`.
pub fn state_of(dir: &Path, case: &Case) -> RunState {
    let summary = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|s| serde_json::from_str::<Summary>(&s).ok());
    let on_disk = Case::from_file(&dir.join("case.toml")).ok();
    match (summary, on_disk) {
        (Some(s), Some(c)) if s.status == "completed" => {
            if c == *case {
                RunState::Completed
            } else {
                RunState::Changed
            }
        }
        (None, None) if !dir.exists() => RunState::Missing,
        _ => RunState::Incomplete,
    }
}

/// Run `case` in `dir` unless it is completed there (None when skipped): resumed from a usable
/// checkpoint of the same case and options, restarted from scratch otherwise. `template` gives
/// every setting but the directory.
pub fn execute_in(
    dir: &Path,
    case: &Case,
    template: &RunConfig,
    obs: &mut dyn Observer,
) -> Result<Option<Summary>, RunError> {
    let cfg = RunConfig {
        out_dir: dir.to_path_buf(),
        ..template.clone()
    };
    match state_of(dir, case) {
        RunState::Completed => return Ok(None),
        RunState::Missing => {}
        RunState::Incomplete if resumable(dir, case, &cfg) => {
            return crate::run::resume(dir, &cfg, obs).map(Some);
        }
        RunState::Changed | RunState::Incomplete => {
            // restart from scratch: the earlier run's files are removed under the directory's
            // lock (`--force`), so a run that another process is writing there is left alone
            let cfg = RunConfig { force: true, ..cfg };
            return run(case, &cfg, obs).map(Some);
        }
    }
    run(case, &cfg, obs).map(Some)
}

/// Whether `dir` holds a checkpoint of this very case and options.
fn resumable(dir: &Path, case: &Case, cfg: &RunConfig) -> bool {
    let same_case = Case::from_file(&dir.join("case.toml")).is_ok_and(|c| c == *case);
    same_case
        && crate::run::checkpoint_options(dir)
            .is_ok_and(|(_, _, s, d)| s == cfg.snapshots && d == cfg.decomposition)
}

/// Why what a sweep directory runs cannot be recorded in it.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error(
        "{path} records another {what} ({recorded}); a {dir_kind} directory holds one {what}: \
         give this one another --out, or remove that directory"
    )]
    Other {
        path: String,
        what: &'static str,
        dir_kind: &'static str,
        recorded: String,
    },
    #[error(transparent)]
    Locked(#[from] Box<RunError>),
}

/// Write `value` as `root/file`, or check that it is the one recorded there (several processes
/// may run one sweep); another one is refused (`describe` says what it holds), an unreadable
/// record (an older format, a partial file) replaced. Read and write are done under the root's
/// lock.
pub fn record_once<T: Serialize + DeserializeOwned + PartialEq>(
    root: &Path,
    file: &str,
    value: &T,
    what: &'static str,
    dir_kind: &'static str,
    describe: impl Fn(&T) -> String,
) -> Result<(), RecordError> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| RecordError::Io { path, source }
    };
    std::fs::create_dir_all(root).map_err(io(root))?;
    let _lock = crate::run::dir::lock(root).map_err(Box::new)?;
    let path = root.join(file);
    if let Ok(text) = std::fs::read_to_string(&path)
        && let Ok(old) = toml::from_str::<T>(&text)
    {
        if old == *value {
            return Ok(());
        }
        return Err(RecordError::Other {
            path: path.display().to_string(),
            what,
            dir_kind,
            recorded: describe(&old),
        });
    }
    let text = toml::to_string(value).expect("a sweep record serialises");
    crate::output::atomic_write(&path, text.as_bytes()).map_err(io(&path))
}
