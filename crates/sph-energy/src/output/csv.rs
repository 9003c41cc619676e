//! CSV time series: one header row, every row written whole as it comes (no buffer), full
//! round-trip precision; and their reader.

use std::fmt::Write as _;
use std::fs::{self, File};
use std::io::{self, Write};
use std::path::Path;

/// A CSV time series with one header row; every row is written with one call as it comes, and a
/// row whose write fails (a full disk, a file-size limit) is cut off again, so the file always
/// ends with a whole row.
pub struct CsvSeries {
    out: File,
    columns: usize,
    bytes: u64,
}

impl CsvSeries {
    /// Create (truncate) `path` and write the header.
    pub fn create(path: &Path, header: &[&str]) -> io::Result<Self> {
        super::atomic::ensure_regular_or_absent(path)?;
        let mut out = File::create(path)?;
        let line = format!("{}\n", header.join(","));
        out.write_all(line.as_bytes())?;
        Ok(Self {
            out,
            columns: header.len(),
            bytes: line.len() as u64,
        })
    }

    /// Reopen a series for appending after its first `bytes` bytes (the length recorded in a
    /// checkpoint): rows written after that point are dropped, so none is duplicated. The file must
    /// start with `header` and be at least `bytes` long.
    pub fn resume(path: &Path, header: &[&str], bytes: u64) -> io::Result<Self> {
        let bad = |why: String| io::Error::new(io::ErrorKind::InvalidData, why);
        super::atomic::ensure_regular_or_absent(path)?;
        let mut f = fs::OpenOptions::new().read(true).write(true).open(path)?;
        let len = f.metadata()?.len();
        if len < bytes {
            return Err(bad(format!(
                "{len} bytes, fewer than the {bytes} recorded in the checkpoint"
            )));
        }
        let want = format!("{}\n", header.join(","));
        let mut head = vec![0u8; want.len()];
        io::Read::read_exact(&mut f, &mut head)?;
        if head != want.as_bytes() {
            return Err(bad("its header differs from this run's columns".into()));
        }
        f.set_len(bytes)?;
        io::Seek::seek(&mut f, io::SeekFrom::End(0))?;
        Ok(Self {
            out: f,
            columns: header.len(),
            bytes,
        })
    }

    /// Bytes in the file so far (all flushed).
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Append one row of formatted cells ([`format_f64`] for numbers) and write it.
    pub fn row(&mut self, cells: &[String]) -> io::Result<()> {
        debug_assert_eq!(cells.len(), self.columns);
        let mut line = cells.join(",");
        line.push('\n');
        if let Err(e) = self.out.write_all(line.as_bytes()) {
            // cut a partly written row off again (best effort: the write error is what counts)
            let _ = self.out.set_len(self.bytes);
            let _ = io::Seek::seek(&mut self.out, io::SeekFrom::Start(self.bytes));
            return Err(e);
        }
        self.bytes += line.len() as u64;
        Ok(())
    }
}

/// A number as the CSV files hold it: the shortest form that reads back to the same f64
/// (`{:e}`), with −0 written as 0.
pub fn format_f64(v: f64) -> String {
    let mut s = String::new();
    write!(s, "{:e}", v + 0.0).expect("writing to a String");
    s
}

/// Read a CSV written by [`CsvSeries`]: (header, rows).
pub fn read_csv(path: &Path) -> io::Result<(Vec<String>, Vec<Vec<f64>>)> {
    let text = fs::read_to_string(path)?;
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let bad = |why: String| {
            io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{}: line {}: {why}", path.display(), k + 2),
            )
        };
        let row: Vec<f64> = line
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| bad(e.to_string()))?;
        // every reader indexes a row by the header's columns
        if row.len() != header.len() {
            return Err(bad(format!(
                "{} values where the header names {} columns (a cut or damaged file?)",
                row.len(),
                header.len()
            )));
        }
        rows.push(row);
    }
    Ok((header, rows))
}
