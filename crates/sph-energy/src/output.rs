//! Writers: atomic file replacement, the energy CSV, VTU snapshots with a ParaView `.pvd`
//! collection, and JSON summaries. Nothing here changes the simulated state.

use base64::Engine;
use std::fmt::Write as _;
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Write `bytes` to `path` atomically: a temporary file in the same directory, flushed and synced,
/// then renamed over the target. A failed write leaves the previous file intact.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"))?;
    let tmp = dir.join(format!(".{}.tmp", name.to_string_lossy()));
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// A CSV time series with one header row; every row is flushed as it is written.
pub struct CsvSeries {
    out: BufWriter<File>,
    columns: usize,
    bytes: u64,
}

impl CsvSeries {
    /// Create (truncate) `path` and write the header.
    pub fn create(path: &Path, header: &[&str]) -> io::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        let line = format!("{}\n", header.join(","));
        out.write_all(line.as_bytes())?;
        out.flush()?;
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
            out: BufWriter::new(f),
            columns: header.len(),
            bytes,
        })
    }

    /// Bytes in the file so far (all flushed).
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Append one row (full round-trip precision) and flush it.
    pub fn row(&mut self, values: &[f64]) -> io::Result<()> {
        debug_assert_eq!(values.len(), self.columns);
        let mut line = String::with_capacity(24 * values.len());
        for (k, v) in values.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            write!(line, "{v:e}").expect("writing to a String");
        }
        line.push('\n');
        self.out.write_all(line.as_bytes())?;
        self.out.flush()?;
        self.bytes += line.len() as u64;
        Ok(())
    }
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
        let row: Result<Vec<f64>, _> = line.split(',').map(|s| s.trim().parse::<f64>()).collect();
        rows.push(row.map_err(|e| {
            io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{}: line {}: {e}", path.display(), k + 2),
            )
        })?);
    }
    Ok((header, rows))
}

/// One point-data array of a VTU file.
pub enum PointField<'a> {
    Scalar(&'a str, &'a [f64]),
    /// 2D vector (x, z) written as a 3-component vector (x, z, 0).
    Vector(&'a str, &'a [[f64; 2]]),
    Id(&'a str, &'a [u64]),
    /// 0/1 flags (UInt8).
    Flag(&'a str, &'a [u8]),
}

fn b64_block(bytes: &[u8]) -> String {
    // VTK "binary" inline format: base64 of (UInt64 byte count ++ data).
    let mut buf = Vec::with_capacity(bytes.len() + 8);
    buf.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    buf.extend_from_slice(bytes);
    base64::engine::general_purpose::STANDARD.encode(&buf)
}

fn f64_bytes(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(|x| x.to_le_bytes()).collect()
}

/// VTK XML UnstructuredGrid (.vtu) of particles as vertex cells, little-endian, base64 binary.
/// Points are written as (x, z, 0) so that ParaView shows the x–z plane in its default 2D view.
pub fn vtu_string(pos: &[[f64; 2]], fields: &[PointField]) -> String {
    let n = pos.len();
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    s.push_str("<UnstructuredGrid>\n");
    let _ = writeln!(s, "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">");
    s.push_str("<PointData>\n");
    for f in fields {
        match f {
            PointField::Scalar(name, v) => {
                assert_eq!(v.len(), n);
                let _ = writeln!(
                    s,
                    "<DataArray type=\"Float64\" Name=\"{name}\" format=\"binary\">\n{}\n</DataArray>",
                    b64_block(&f64_bytes(v.iter().copied()))
                );
            }
            PointField::Vector(name, v) => {
                assert_eq!(v.len(), n);
                let _ = writeln!(
                    s,
                    "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"binary\">\n{}\n</DataArray>",
                    b64_block(&f64_bytes(v.iter().flat_map(|a| [a[0], a[1], 0.0])))
                );
            }
            PointField::Id(name, v) => {
                assert_eq!(v.len(), n);
                let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
                let _ = writeln!(
                    s,
                    "<DataArray type=\"UInt64\" Name=\"{name}\" format=\"binary\">\n{}\n</DataArray>",
                    b64_block(&bytes)
                );
            }
            PointField::Flag(name, v) => {
                assert_eq!(v.len(), n);
                let _ = writeln!(
                    s,
                    "<DataArray type=\"UInt8\" Name=\"{name}\" format=\"binary\">\n{}\n</DataArray>",
                    b64_block(v)
                );
            }
        }
    }
    s.push_str("</PointData>\n<Points>\n");
    let _ = writeln!(
        s,
        "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"binary\">\n{}\n</DataArray>",
        b64_block(&f64_bytes(pos.iter().flat_map(|p| [p[0], p[1], 0.0])))
    );
    s.push_str("</Points>\n<Cells>\n");
    let conn: Vec<u8> = (0..n as u64).flat_map(|i| i.to_le_bytes()).collect();
    let offs: Vec<u8> = (1..=n as u64).flat_map(|i| i.to_le_bytes()).collect();
    let types: Vec<u8> = vec![1u8; n]; // VTK_VERTEX
    let _ = writeln!(
        s,
        "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"binary\">\n{}\n</DataArray>",
        b64_block(&conn)
    );
    let _ = writeln!(
        s,
        "<DataArray type=\"Int64\" Name=\"offsets\" format=\"binary\">\n{}\n</DataArray>",
        b64_block(&offs)
    );
    let _ = writeln!(
        s,
        "<DataArray type=\"UInt8\" Name=\"types\" format=\"binary\">\n{}\n</DataArray>",
        b64_block(&types)
    );
    s.push_str("</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// A ParaView collection (.pvd) of time-stamped snapshots, rewritten atomically after each one.
#[derive(Debug, Default, Clone)]
pub struct Collection {
    entries: Vec<(f64, String)>,
}

impl Collection {
    pub fn from_entries(entries: Vec<(f64, String)>) -> Self {
        Self { entries }
    }

    pub fn push(&mut self, t: f64, file: String) {
        self.entries.push((t, file));
    }

    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    pub fn to_xml(&self) -> String {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
        );
        for (t, f) in &self.entries {
            let _ = writeln!(
                s,
                "<DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{f}\"/>"
            );
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        s
    }

    pub fn write(&self, path: &Path) -> io::Result<()> {
        atomic_write(path, self.to_xml().as_bytes())
    }
}

/// `dir/name`, creating `dir` if needed.
pub fn ensure_dir(dir: &Path) -> io::Result<PathBuf> {
    fs::create_dir_all(dir)?;
    Ok(dir.to_path_buf())
}

/// The arrays of a VTU file written by [`vtu_string`] (or any VTK XML UnstructuredGrid with
/// base64 "binary" arrays and a UInt64 header), converted to f64.
#[derive(Debug, Default, Clone)]
pub struct VtuData {
    /// (name, components, values); the point coordinates are named "Points".
    pub arrays: Vec<(String, usize, Vec<f64>)>,
}

impl VtuData {
    pub fn get(&self, name: &str) -> Option<(usize, &[f64])> {
        self.arrays
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, c, v)| (*c, v.as_slice()))
    }
}

fn bad(path: &Path, what: impl std::fmt::Display) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!("{}: {what}", path.display()),
    )
}

/// Read a VTU snapshot (see [`VtuData`]).
pub fn read_vtu(path: &Path) -> io::Result<VtuData> {
    use quick_xml::Reader;
    use quick_xml::events::Event;
    let text = fs::read_to_string(path)?;
    let mut reader = Reader::from_str(&text);
    let mut out = VtuData::default();
    let mut current: Option<(String, String, usize)> = None;
    loop {
        match reader.read_event().map_err(|e| bad(path, e))? {
            Event::Start(e) if AsRef::<str>::as_ref(&e.name()) == "DataArray" => {
                let (mut name, mut ty, mut comps) = ("Points".to_string(), String::new(), 1usize);
                for a in e.attributes() {
                    let a = a.map_err(|e| bad(path, e))?;
                    let v = a.value.to_string();
                    match AsRef::<str>::as_ref(&a.key) {
                        "Name" => name = v,
                        "type" => ty = v,
                        "NumberOfComponents" => {
                            comps = v.parse().map_err(|e| bad(path, e))?;
                        }
                        "format" if v != "binary" => {
                            return Err(bad(path, format!("array format {v} is not supported")));
                        }
                        _ => {}
                    }
                }
                current = Some((name, ty, comps));
            }
            Event::Text(t) => {
                if let Some((name, ty, comps)) = current.take() {
                    let raw = base64::engine::general_purpose::STANDARD
                        .decode(AsRef::<str>::as_ref(&t).trim())
                        .map_err(|e| bad(path, format!("array {name}: {e}")))?;
                    if raw.len() < 8 {
                        return Err(bad(path, format!("array {name} is truncated")));
                    }
                    let len = u64::from_le_bytes(raw[..8].try_into().expect("8 bytes")) as usize;
                    let data = &raw[8..];
                    if len != data.len() {
                        return Err(bad(
                            path,
                            format!(
                                "array {name}: header says {len} bytes, found {}",
                                data.len()
                            ),
                        ));
                    }
                    let values: Vec<f64> = match ty.as_str() {
                        "Float64" => data
                            .chunks_exact(8)
                            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                            .collect(),
                        "UInt64" => data
                            .chunks_exact(8)
                            .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")) as f64)
                            .collect(),
                        "Int64" => data
                            .chunks_exact(8)
                            .map(|c| i64::from_le_bytes(c.try_into().expect("8 bytes")) as f64)
                            .collect(),
                        "UInt8" => data.iter().map(|&b| b as f64).collect(),
                        other => {
                            return Err(bad(
                                path,
                                format!("array {name}: type {other} is not supported"),
                            ));
                        }
                    };
                    out.arrays.push((name, comps, values));
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    Ok(out)
}

/// The (time, file) entries of a `.pvd` collection, files relative to the collection's folder.
pub fn read_pvd(path: &Path) -> io::Result<Vec<(f64, String)>> {
    use quick_xml::Reader;
    use quick_xml::events::Event;
    let text = fs::read_to_string(path)?;
    let mut reader = Reader::from_str(&text);
    let mut out = Vec::new();
    loop {
        match reader.read_event().map_err(|e| bad(path, e))? {
            Event::Empty(e) | Event::Start(e) if AsRef::<str>::as_ref(&e.name()) == "DataSet" => {
                let (mut t, mut f) = (None, None);
                for a in e.attributes() {
                    let a = a.map_err(|e| bad(path, e))?;
                    match AsRef::<str>::as_ref(&a.key) {
                        "timestep" => t = Some(a.value.parse::<f64>().map_err(|e| bad(path, e))?),
                        "file" => f = Some(a.value.to_string()),
                        _ => {}
                    }
                }
                match (t, f) {
                    (Some(t), Some(f)) => out.push((t, f)),
                    _ => return Err(bad(path, "a DataSet lacks timestep or file")),
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    Ok(out)
}
