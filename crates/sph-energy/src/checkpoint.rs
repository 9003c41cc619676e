//! Compact binary checkpoints: a versioned container with a CRC-32 of its payload, written
//! atomically (temporary name, then rename), and the little-endian codec the run driver uses to
//! put its state in it. Every f64 is stored as its bit pattern, so a resumed run continues from
//! exactly the same numbers.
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
use crate::particles::Vec2;
use crate::particles::{Accumulators, State};
use std::path::Path;
use thiserror::Error;

/// The file's first eight bytes.
pub const MAGIC: &[u8; 8] = b"SPHECKPT";
/// Format version; bump it whenever the payload layout changes.
pub const VERSION: u32 = 1;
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
    if found != len {
        return Err(CheckpointError::Truncated {
            path: p(),
            expected: len,
            found,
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

/// Little-endian encoder.
#[derive(Debug, Default)]
pub struct Encoder {
    pub bytes: Vec<u8>,
}

impl Encoder {
    pub fn u64(&mut self, v: u64) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    pub fn bool(&mut self, v: bool) {
        self.bytes.push(v as u8);
    }
    pub fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.bytes.extend_from_slice(s.as_bytes());
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for &x in v {
            self.f64(x);
        }
    }
    pub fn vec2s(&mut self, v: &[Vec2]) {
        self.u64(v.len() as u64);
        for p in v {
            self.f64(p[0]);
            self.f64(p[1]);
        }
    }
    pub fn opt_f64_pair(&mut self, v: Option<(f64, f64)>) {
        self.bool(v.is_some());
        let (a, b) = v.unwrap_or((0.0, 0.0));
        self.f64(a);
        self.f64(b);
    }
    /// The particle state, bit for bit.
    pub fn state(&mut self, s: &State) {
        self.vec2s(&s.pos);
        self.vec2s(&s.vel);
        self.f64s(&s.rho);
        self.f64s(&s.e);
        self.f64s(&s.mass);
        self.u64(s.id.len() as u64);
        for &i in &s.id {
            self.u64(i);
        }
        self.f64(s.t);
        let a = &s.acc;
        for v in [a.de_db, a.de_visc_wall, a.de_wall, a.de_c] {
            self.f64(v);
        }
    }
}

/// Little-endian decoder with bounds checks (a malformed payload is an error, never a panic).
#[derive(Debug)]
pub struct Decoder<'a> {
    bytes: &'a [u8],
    at: usize,
}

/// What a decoding step found wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Malformed(pub String);

impl<'a> Decoder<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], Malformed> {
        if self.bytes.len() - self.at < n {
            return Err(Malformed(format!("ends inside {what}")));
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    pub fn u64(&mut self, what: &str) -> Result<u64, Malformed> {
        Ok(u64::from_le_bytes(
            self.take(8, what)?.try_into().expect("8 bytes"),
        ))
    }
    pub fn f64(&mut self, what: &str) -> Result<f64, Malformed> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    pub fn bool(&mut self, what: &str) -> Result<bool, Malformed> {
        match self.take(1, what)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(Malformed(format!("{what}: {b} is not a boolean"))),
        }
    }
    fn len(&mut self, what: &str, item: usize) -> Result<usize, Malformed> {
        let n = self.u64(what)?;
        if n > ((self.bytes.len() - self.at) / item) as u64 {
            return Err(Malformed(format!("{what}: length {n} exceeds the payload")));
        }
        Ok(n as usize)
    }
    pub fn str(&mut self, what: &str) -> Result<String, Malformed> {
        let n = self.len(what, 1)?;
        String::from_utf8(self.take(n, what)?.to_vec())
            .map_err(|_| Malformed(format!("{what} is not UTF-8")))
    }
    pub fn f64s(&mut self, what: &str) -> Result<Vec<f64>, Malformed> {
        let n = self.len(what, 8)?;
        (0..n).map(|_| self.f64(what)).collect()
    }
    pub fn vec2s(&mut self, what: &str) -> Result<Vec<Vec2>, Malformed> {
        let n = self.len(what, 16)?;
        (0..n)
            .map(|_| Ok([self.f64(what)?, self.f64(what)?]))
            .collect()
    }
    pub fn opt_f64_pair(&mut self, what: &str) -> Result<Option<(f64, f64)>, Malformed> {
        let some = self.bool(what)?;
        let (a, b) = (self.f64(what)?, self.f64(what)?);
        Ok(some.then_some((a, b)))
    }
    pub fn state(&mut self) -> Result<State, Malformed> {
        let pos = self.vec2s("positions")?;
        let vel = self.vec2s("velocities")?;
        let rho = self.f64s("densities")?;
        let e = self.f64s("internal energies")?;
        let mass = self.f64s("masses")?;
        let n = self.len("ids", 8)?;
        let id = (0..n)
            .map(|_| self.u64("ids"))
            .collect::<Result<Vec<_>, _>>()?;
        let t = self.f64("time")?;
        let acc = Accumulators {
            de_db: self.f64("accumulators")?,
            de_visc_wall: self.f64("accumulators")?,
            de_wall: self.f64("accumulators")?,
            de_c: self.f64("accumulators")?,
        };
        let np = pos.len();
        if [vel.len(), rho.len(), e.len(), mass.len(), id.len()]
            .iter()
            .any(|&l| l != np)
        {
            return Err(Malformed("particle arrays of different lengths".into()));
        }
        Ok(State {
            pos,
            vel,
            rho,
            e,
            mass,
            id,
            t,
            acc,
        })
    }
    /// Error unless every byte was read.
    pub fn finish(&self) -> Result<(), Malformed> {
        if self.at == self.bytes.len() {
            Ok(())
        } else {
            Err(Malformed(format!(
                "{} bytes left over",
                self.bytes.len() - self.at
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> State {
        State {
            pos: vec![[0.1, -0.2], [f64::MIN_POSITIVE, 1e300]],
            vel: vec![[1.0 / 3.0, -0.0], [2.0, 3.0]],
            rho: vec![1.001, 0.999],
            e: vec![0.0, 1e-17],
            mass: vec![1e-4, 1e-4],
            id: vec![7, 3],
            t: 0.123456789,
            acc: Accumulators {
                de_db: -0.5,
                de_visc_wall: -0.1,
                de_wall: 1e-9,
                de_c: 0.25,
            },
        }
    }

    #[test]
    fn state_round_trips_bit_for_bit() {
        let s = sample();
        let mut enc = Encoder::default();
        enc.state(&s);
        enc.str("tail");
        let mut dec = Decoder::new(&enc.bytes);
        let back = dec.state().unwrap();
        assert_eq!(dec.str("tail").unwrap(), "tail");
        dec.finish().unwrap();
        assert_eq!(back.vel[0][1].to_bits(), (-0.0f64).to_bits());
        assert_eq!(back, s);
    }

    #[test]
    fn every_truncation_of_a_payload_is_an_error_not_a_panic() {
        let mut enc = Encoder::default();
        enc.state(&sample());
        for cut in 0..enc.bytes.len() {
            let mut dec = Decoder::new(&enc.bytes[..cut]);
            assert!(dec.state().is_err(), "cut at {cut}");
        }
    }
}
