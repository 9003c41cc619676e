//! VTK XML UnstructuredGrid (.vtu) snapshots of particles, base64 binary, and their reader.

use base64::Engine;
use std::fmt::Write as _;
use std::fs;
use std::io;
use std::path::Path;

/// One point-data array of a VTU file.
pub enum PointField<'a> {
    Scalar(&'a str, &'a [f64]),
    /// 2D vector (x, z) written as a 3-component vector (x, z, 0).
    Vector(&'a str, &'a [[f64; 2]]),
    /// 3D vector (x, y, z).
    Vector3(&'a str, &'a [[f64; 3]]),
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
/// 2D points are written as (x, z, 0) so that ParaView shows the x–z plane in its default 2D
/// view; 3D points as they are.
pub fn vtu_string<const D: usize>(pos: &[[f64; D]], fields: &[PointField]) -> String {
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
            PointField::Vector3(name, v) => {
                assert_eq!(v.len(), n);
                let _ = writeln!(
                    s,
                    "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"binary\">\n{}\n</DataArray>",
                    b64_block(&f64_bytes(v.iter().flatten().copied()))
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
        b64_block(&f64_bytes(pos.iter().flat_map(|p| std::array::from_fn::<
            f64,
            3,
            _,
        >(|a| {
            p.get(a).copied().unwrap_or(0.0)
        }))))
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

pub(super) fn bad(path: &Path, what: impl std::fmt::Display) -> io::Error {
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
