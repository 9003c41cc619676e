//! The checkpoint container: a versioned file with a CRC-32 of its payload, written atomically
//! (temporary name, then rename). What the payload holds is the run driver's business
//! (`run::book`); it is encoded so that every f64 keeps its bit pattern.
//!
//! Layout (all integers little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `SPHECKPT` |
//! | 4 | format version ([`VERSION`]) |
//! | 8 | payload length |
//! | 4 | CRC-32 (IEEE) of the payload |
//! | n | payload |

use crate::output::atomic_write;
use std::path::Path;
use thiserror::Error;

/// The file's first eight bytes.
pub const MAGIC: &[u8; 8] = b"SPHECKPT";
/// Format version; bump it whenever the payload layout changes.
pub const VERSION: u32 = 12;
const HEADER: usize = 8 + 4 + 8 + 4;

/// Why a checkpoint cannot be used.
#[derive(Debug, Error)]
pub enum CheckpointError {
    #[error("checkpoint {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("checkpoint {path} is not a sph-energy checkpoint (bad magic bytes)")]
    Magic { path: String },
    #[error(
        "checkpoint {path} has format version {found}; this build reads version {VERSION} \
         (resume it with the sph-energy version that wrote it)"
    )]
    Version { path: String, found: u32 },
    #[error("checkpoint {path} is truncated: {expected} payload bytes announced, {found} present")]
    Truncated {
        path: String,
        expected: u64,
        found: u64,
    },
    #[error(
        "checkpoint {path} has {extra} bytes after its payload of {expected} bytes (not a file \
         this version wrote)"
    )]
    TrailingBytes {
        path: String,
        expected: u64,
        extra: u64,
    },
    #[error(
        "checkpoint {path} is corrupted: CRC-32 {found:08x} of the payload, {expected:08x} recorded"
    )]
    Checksum {
        path: String,
        expected: u32,
        found: u32,
    },
    #[error("checkpoint {path}: malformed payload ({what})")]
    Malformed { path: String, what: String },
}

/// Wrap `payload` in the container and write it atomically to `path`.
pub fn write(path: &Path, payload: &[u8]) -> std::io::Result<()> {
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(payload).to_le_bytes());
    out.extend_from_slice(payload);
    atomic_write(path, &out)
}

/// Read `path`, check magic, version, length and checksum, and return the payload.
pub fn read(path: &Path) -> Result<Vec<u8>, CheckpointError> {
    let p = || path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io { path: p(), source })?;
    if bytes.len() < 8 || &bytes[..8] != MAGIC {
        return Err(CheckpointError::Magic { path: p() });
    }
    if bytes.len() < HEADER {
        return Err(CheckpointError::Truncated {
            path: p(),
            expected: HEADER as u64,
            found: bytes.len() as u64,
        });
    }
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
    let version = u32_at(8);
    if version != VERSION {
        return Err(CheckpointError::Version {
            path: p(),
            found: version,
        });
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let found = (bytes.len() - HEADER) as u64;
    if found < len {
        return Err(CheckpointError::Truncated {
            path: p(),
            expected: len,
            found,
        });
    }
    if found > len {
        return Err(CheckpointError::TrailingBytes {
            path: p(),
            expected: len,
            extra: found - len,
        });
    }
    let payload = bytes[HEADER..].to_vec();
    let expected = u32_at(20);
    let crc = crc32fast::hash(&payload);
    if crc != expected {
        return Err(CheckpointError::Checksum {
            path: p(),
            expected,
            found: crc,
        });
    }
    Ok(payload)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A payload round-trips; a truncated, extended, flipped or foreign file is refused with the
    /// message that says which.
    #[test]
    fn container_round_trips_and_refuses_damage() {
        let dir = std::env::temp_dir().join(format!("sph-energy-ckpt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("checkpoint.bin");
        let payload: Vec<u8> = (0..=255u8).collect();
        write(&path, &payload).unwrap();
        assert_eq!(read(&path).unwrap(), payload);
        let good = std::fs::read(&path).unwrap();
        let cases: [(Vec<u8>, &str); 4] = [
            (good[..good.len() - 1].to_vec(), "truncated"),
            (
                [good.as_slice(), b"xx"].concat(),
                "2 bytes after its payload",
            ),
            (
                {
                    let mut b = good.clone();
                    b[HEADER + 7] ^= 1;
                    b
                },
                "corrupted",
            ),
            (b"NOTACKPT and more bytes".to_vec(), "bad magic"),
        ];
        for (bytes, want) in cases {
            std::fs::write(&path, &bytes).unwrap();
            let msg = read(&path).unwrap_err().to_string();
            assert!(msg.contains(want), "{msg}");
        }
        let _ = std::fs::remove_dir_all(dir);
    }
}
