//! Writers and readers of the run directory's files: atomic replacement, the CSV series, VTU
//! snapshots with their ParaView collection, the checkpoint container. Nothing here changes the
//! simulated state.

mod atomic;
pub mod checkpoint;
mod csv;
mod pvd;
pub mod snapshot;
mod vtu;

pub use atomic::{atomic_write, ensure_real_dir, ensure_regular_or_absent};
pub use csv::{CsvSeries, format_f64, read_csv};
pub use pvd::{Collection, read_pvd};
pub use vtu::{PointField, VtuData, read_vtu, vtu_string};
