//! What a job will need, checked before it allocates or writes anything: the memory of a run of
//! n particles against what the machine has available, so that an input that cannot fit is
//! refused with the estimate instead of aborting in an allocation minutes later.

use thiserror::Error;

/// Resident memory per particle of a run, with margin: the state, the RK4 stages, the cell lists,
/// the ghosts, the diagnostics and a snapshot's buffers (measured: 630 B per particle for the
/// steps alone and 841 B for a full run at 10⁶ particles, docs/performance.md).
pub const BYTES_PER_PARTICLE: u64 = 1100;

/// Memory of the process besides the particles (the binary, the thread stacks, the buffers).
pub const FIXED_BYTES: u64 = 64 << 20;

/// Memory a run of `particles` particles needs (an estimate, see [`BYTES_PER_PARTICLE`]).
pub fn run_bytes(particles: usize) -> u64 {
    FIXED_BYTES.saturating_add((particles as u64).saturating_mul(BYTES_PER_PARTICLE))
}

/// Resident memory per dummy wall particle: its position, volume and flags, and its ghost
/// arrays and cell-list entries when fluid is in reach (an upper estimate).
pub const BYTES_PER_WALL_PARTICLE: u64 = 200;

/// Memory of `walls` dummy wall particles.
pub fn wall_bytes(walls: usize) -> u64 {
    (walls as u64).saturating_mul(BYTES_PER_WALL_PARTICLE)
}

/// The memory the machine has available now (Linux: MemAvailable of /proc/meminfo).
pub fn available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// A job that needs more memory than the machine has.
#[derive(Debug, Error, PartialEq)]
#[error(
    "{what} needs about {:.1} GB of memory; this machine has {:.1} GB available",
    *need as f64 / 1e9,
    *available as f64 / 1e9
)]
pub struct TooLarge {
    pub what: String,
    pub need: u64,
    pub available: u64,
}

/// The process's peak resident memory in bytes (VmHWM of /proc/self/status), where the system
/// says (Linux).
pub fn peak_rss() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Refuse `need` bytes for `what` if they exceed `available` (when it is known).
pub fn check(what: &str, need: u64, available: Option<u64>) -> Result<(), TooLarge> {
    match available {
        Some(a) if need > a => Err(TooLarge {
            what: what.to_string(),
            need,
            available: a,
        }),
        _ => Ok(()),
    }
}

/// [`check`] against this machine's available memory.
pub fn check_here(what: &str, need: u64) -> Result<(), TooLarge> {
    check(what, need, available_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_job_larger_than_the_memory_is_refused_with_the_estimate() {
        let need = run_bytes(49_000_000);
        assert!(need > 53_000_000_000 && need < 55_000_000_000);
        let e = check("a run of 49000000 particles", need, Some(23 << 30)).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("a run of 49000000 particles needs about 54.0 GB")
                && msg.contains("24.7 GB available"),
            "{msg}"
        );
        assert!(check("small", run_bytes(1000), Some(23 << 30)).is_ok());
        assert!(check("unknown machine", u64::MAX, None).is_ok());
        assert!(available_bytes().is_some_and(|b| b > 0));
    }
}
