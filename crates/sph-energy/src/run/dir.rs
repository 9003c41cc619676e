//! The run directory: one writer at a time (an advisory lock held for the whole run), and a new
//! run never mixing its files with those of an earlier one (refused unless forced, and then the
//! earlier run's files are removed first).

use super::{CHECKPOINT, RunError, io_err};
use std::fs::{File, TryLockError};
use std::path::{Path, PathBuf};

/// The lock file inside a run directory.
pub const LOCK: &str = ".sph-energy.lock";

/// The files a run writes (what `--force` clears before a new run).
pub const RUN_FILES: &[&str] = &[
    "case.toml",
    "energy.csv",
    "columns.csv",
    "reference.csv",
    "summary.json",
    "snapshots.pvd",
    CHECKPOINT,
    "decomposition.csv",
    "probes.csv",
];

/// The folders a run (or its post-processing) writes.
pub const RUN_DIRS: &[&str] = &["snapshots", "plots"];

/// The lock of a run directory, released when dropped (the file is closed).
#[derive(Debug)]
pub struct DirLock {
    _file: File,
}

/// Take the lock of `dir` (which must exist), or say that another process holds it.
pub fn lock(dir: &Path) -> Result<DirLock, RunError> {
    let path = dir.join(LOCK);
    if std::fs::symlink_metadata(&path).is_ok_and(|m| !m.is_file()) {
        return Err(RunError::Io {
            path: path.display().to_string(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "the lock file is not a regular file",
            ),
        });
    }
    let file = File::options()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(io_err(&path))?;
    // A lock can be held for an instant by a process that has just been forked from one holding
    // it (until its exec closes the descriptor): try a few times over 0.2 s before refusing.
    for attempt in 0.. {
        match file.try_lock() {
            Ok(()) => return Ok(DirLock { _file: file }),
            Err(TryLockError::WouldBlock) if attempt < 10 => {
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            Err(TryLockError::WouldBlock) => {
                return Err(RunError::Locked {
                    dir: dir.display().to_string(),
                });
            }
            Err(TryLockError::Error(source)) => {
                return Err(RunError::Io {
                    path: path.display().to_string(),
                    source,
                });
            }
        }
    }
    unreachable!("the loop returns")
}

/// What of an earlier run `dir` holds (names of the run's files and folders present).
fn earlier_run(dir: &Path) -> Vec<&'static str> {
    RUN_FILES
        .iter()
        .chain(RUN_DIRS)
        .copied()
        .filter(|f| std::fs::symlink_metadata(dir.join(f)).is_ok())
        .collect()
}

/// Create `dir` for a new run and lock it. A directory that holds an earlier run's files is
/// refused, naming what it holds, unless `force`, which removes those files first (a link among
/// them is removed, never followed).
pub fn prepare_fresh(dir: &Path, force: bool) -> Result<DirLock, RunError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let lock = lock(dir)?;
    let found = earlier_run(dir);
    if found.is_empty() {
        return Ok(lock);
    }
    if !force {
        let what = if found.contains(&"summary.json") {
            "a completed run".to_string()
        } else if found.contains(&CHECKPOINT) {
            format!(
                "an interrupted run (continue it with `sph-energy resume {}`)",
                dir.display()
            )
        } else {
            "the files of an earlier run".to_string()
        };
        return Err(RunError::Occupied {
            dir: dir.display().to_string(),
            what,
            files: found.join(", "),
        });
    }
    for f in found {
        let p: PathBuf = dir.join(f);
        let meta = std::fs::symlink_metadata(&p).map_err(io_err(&p))?;
        let removed = if meta.is_dir() {
            std::fs::remove_dir_all(&p)
        } else {
            std::fs::remove_file(&p)
        };
        removed.map_err(io_err(&p))?;
    }
    Ok(lock)
}
