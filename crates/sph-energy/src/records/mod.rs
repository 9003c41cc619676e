//! The output records, in one place: the typed rows of `energy.csv` (with the decomposition's
//! columns), of `decomposition.csv` and of `reference.csv`, each with its one column table
//! (name, meaning, accessor) that the writers and the readers (`analyse`, `report`, `plot`) use,
//! and `summary.json`.

use crate::output::read_csv;
use std::path::Path;

/// One column of a CSV record: its header name, unit, what it holds, whether it is a count
/// (written as an integer), and how to read and set it.
pub struct Column<R> {
    pub name: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
    pub integer: bool,
    pub get: fn(&R) -> f64,
    pub set: fn(&mut R, f64),
}

impl<R> Column<R> {
    /// The value of `r` as the CSV holds it: a count as an integer, a number with full round-trip
    /// precision (and −0 as 0).
    pub fn cell(&self, r: &R) -> String {
        let v = (self.get)(r);
        if self.integer {
            format!("{}", v as u64)
        } else {
            crate::output::format_f64(v)
        }
    }
}

macro_rules! columns {
    (@int) => { false };
    (@int $int:ty) => { true };
    ($r:ty; $($name:expr => $($field:ident).+ $(as $int:ty)?, $unit:literal, $meaning:expr;)*) => {
        &[$(Column::<$r> {
            name: $name,
            unit: $unit,
            meaning: $meaning,
            integer: columns!(@int $($int)?),
            get: |r: &$r| r.$($field).+ as f64,
            set: |r: &mut $r, v: f64| r.$($field).+ = v $(as $int)?,
        }),*]
    };
}

mod energy;
mod losses;
mod summary;

pub use energy::*;
pub use losses::{HELD_BY_WALLS, Losses, TIME_INTEGRATION, share};
pub use summary::*;

pub(crate) fn missing(path: &Path, name: &str) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!("{}: no column `{name}`", path.display()),
    )
}

/// Read a CSV whose columns include every one of `columns` (in any order).
pub fn read_rows<R: Default>(path: &Path, columns: &[Column<R>]) -> std::io::Result<Vec<R>> {
    let (header, rows) = read_csv(path)?;
    let mut idx = Vec::with_capacity(columns.len());
    for c in columns {
        match header.iter().position(|h| h == c.name) {
            Some(k) => idx.push(k),
            None => return Err(missing(path, c.name)),
        }
    }
    Ok(rows
        .iter()
        .map(|r| {
            let mut row = R::default();
            for (c, &k) in columns.iter().zip(&idx) {
                (c.set)(&mut row, r[k]);
            }
            row
        })
        .collect())
}

/// One row of `decomposition.csv`, written by `analyse` from the snapshots of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AnalyseRow {
    pub t: f64,
    pub p_db: f64,
    /// The run's own ∫P_DB dt where energy.csv has the time, else the snapshots' trapezoid.
    pub de_db: f64,
    /// The decomposition at the snapshot, as in energy.csv.
    pub dec: DecompositionRow,
}

/// The columns of `decomposition.csv`, in file order.
pub const ANALYSE_COLUMNS: &[Column<AnalyseRow>] = columns![AnalyseRow;
    "t" => t, "time", "snapshot time";
    "P_DB" => p_db, "power", "P_{D+B} of the snapshot";
    "P_omega" => dec.p_omega, "power", "P_ω^MLS (IV.35)";
    "P_FS_mls" => dec.p_fs_mls, "power", "P_FS^MLS (IV.36)";
    "P_FS_sub" => dec.p_fs_sub, "power", "P_DB - P_omega (IV.37)";
    "dE_omega" => dec.de_omega, "energy", "trapezoid integral of P_omega over the snapshots";
    "dE_FS_mls" => dec.de_fs_mls, "energy", "trapezoid integral of P_FS_mls over the snapshots";
    "dE_FS_sub" => dec.de_fs_sub, "energy", "dE_DB - dE_omega (IV.37)";
    "dE_DB" => de_db, "energy", "the run's own ∫P_DB dt where energy.csv has the time, else the trapezoid";
    "P_B_mls" => dec.p_b_mls, "power", "-3μ Σ ⟨div u⟩² V (theory §0.3)";
    "n_surface" => dec.n_surface as usize, "count", "free-surface particles found";
    "n_mls_flagged" => dec.n_mls_flagged as usize, "count", "particles with an ill-conditioned MLS matrix";
    "P_omega_q" => dec.p_omega_q, "power", "P_ω^Q, quadratic MLS (theory §7.3)";
    "P_FS_q" => dec.p_fs_q, "power", "P_FS^Q, IV.36 on the surface by the quadratic fit (theory §7.3)";
    "dE_omega_q" => dec.de_omega_q, "energy", "trapezoid integral of P_omega_q over the snapshots";
    "dE_FS_q" => dec.de_fs_q, "energy", "trapezoid integral of P_FS_q over the snapshots";
    "dE_FS_sub_q" => dec.de_fs_sub_q, "energy", "dE_DB - dE_omega_q - dE_B_q";
    "P_B_q" => dec.p_b_q, "power", "P_B^Q (theory §7.3)";
    "dE_B_q" => dec.de_b_q, "energy", "trapezoid integral of P_B_q over the snapshots";
    "P_DB_q" => dec.p_db_q, "power", "the continuum P_DB by the second-order gradient (theory §7.4)";
    "dE_DB_q" => dec.de_db_q, "energy", "trapezoid integral of P_DB_q over the snapshots";
];

/// One row of `reference.csv`, the linear viscous reference (energies divided by E_M0).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ReferenceRow {
    pub t: f64,
    pub e_k: f64,
    pub e_p: f64,
    pub e_m: f64,
    pub de_omega: f64,
    pub de_fs: f64,
}

/// The columns of `reference.csv`, in file order.
pub const REFERENCE_COLUMNS: &[Column<ReferenceRow>] = columns![ReferenceRow;
    "t" => t, "time", "time";
    "E_K" => e_k, "E_M0", "E_K/E_M0";
    "E_P" => e_p, "E_M0", "ΔE_P/E_M0";
    "E_M" => e_m, "E_M0", "E_M/E_M0";
    "dE_omega" => de_omega, "E_M0", "ΔE_ω/E_M0";
    "dE_FS" => de_fs, "E_M0", "ΔE_FS/E_M0";
];

/// Write a reference series as reference.csv, columns [`REFERENCE_COLUMNS`] (atomically).
pub fn write_reference(
    series: &crate::analytic::Series,
    path: &std::path::Path,
) -> std::io::Result<()> {
    let names: Vec<&str> = REFERENCE_COLUMNS.iter().map(|c| c.name).collect();
    let mut s = names.join(",");
    s.push('\n');
    for i in 0..series.len() {
        let row = ReferenceRow {
            t: series.t[i],
            e_k: series.e_k[i],
            e_p: series.e_p[i],
            e_m: series.e_m[i],
            de_omega: series.de_omega[i],
            de_fs: series.de_fs[i],
        };
        let cells: Vec<String> = REFERENCE_COLUMNS.iter().map(|c| c.cell(&row)).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    crate::output::atomic_write(path, s.as_bytes())
}

/// The text of `columns.csv`, the run directory's sidecar: for every column of energy.csv,
/// decomposition.csv and reference.csv its file, name, quantity, unit and meaning. `si` says
/// whether the case is in SI units (lengths in m, ρ0 in kg/m³, g in m/s²): energies are then per
/// metre of span, J/m; otherwise the unit column says "case units" (the standing wave:
/// H = g = ρ0 = 1, energies in ρ0 g H³). `E_M0` means divided by E_M0; `1` a ratio.
pub fn columns_csv(si: bool) -> String {
    let quote = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    let unit = |quantity: &str| -> &'static str {
        match (quantity, si) {
            ("energy", true) => "J/m",
            ("power", true) => "W/m",
            ("time", true) => "s",
            ("energy", false) => "energy per span (case units)",
            ("power", false) => "power per span (case units)",
            ("time", false) => "time (case units)",
            ("E_M0", _) => "E_M0",
            ("count", _) => "count",
            _ => "1",
        }
    };
    let mut out = String::from("file,column,quantity,unit,meaning\n");
    let mut add = |file: &str, name: &str, quantity: &str, meaning: &str| {
        out.push_str(&format!(
            "{file},{name},{quantity},{},{}\n",
            quote(unit(quantity)),
            quote(meaning)
        ));
    };
    for c in ENERGY_COLUMNS {
        add("energy.csv", c.name, c.unit, c.meaning);
    }
    for c in EXTRAS_COLUMNS {
        add("energy.csv", c.name, c.unit, c.meaning);
    }
    for c in TANK_COLUMNS {
        add("energy.csv", c.name, c.unit, c.meaning);
    }
    for c in HELD_COLUMNS {
        add("energy.csv", c.name, c.unit, c.meaning);
    }
    for c in LES_COLUMNS {
        add("energy.csv", c.name, c.unit, c.meaning);
    }
    for c in DECOMPOSITION_COLUMNS {
        add("energy.csv", c.name, c.unit, c.meaning);
    }
    for c in ANALYSE_COLUMNS {
        add("decomposition.csv", c.name, c.unit, c.meaning);
    }
    for c in REFERENCE_COLUMNS {
        add("reference.csv", c.name, c.unit, c.meaning);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ledger::Budget;

    /// Every term of the ledger has its integral and its power in energy.csv, each once, and
    /// the residuals' formulas name the terms their closures subtract.
    #[test]
    fn every_ledger_term_has_its_columns() {
        let names: Vec<&str> = EnergyRow::header(Groups::ALL, true);
        for t in &Budget::TERMS {
            for col in [t.energy, t.power] {
                let n = names.iter().filter(|n| **n == col).count();
                assert_eq!(n, 1, "term `{}`: column {col} found {n} times", t.key);
            }
        }
        let meaning = |name: &str| {
            ENERGY_COLUMNS
                .iter()
                .find(|c| c.name == name)
                .unwrap()
                .meaning
        };
        for t in &Budget::TERMS {
            assert_eq!(
                meaning("residual").contains(&format!(" - {}", t.energy)),
                t.mechanical,
                "{}",
                t.key
            );
            assert_eq!(
                meaning("residual_internal").contains(&format!(" - {}", t.energy)),
                t.internal,
                "{}",
                t.key
            );
        }
        // a row reads its budget back from those columns
        let mut row = EnergyRow {
            extras: Some(ExtrasRow::default()),
            tank: Some(TankRow::default()),
            les: Some(LesRow::default()),
            faces: Some(FacesRow::default()),
            ..EnergyRow::default()
        };
        let want = Budget::from_values([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]);
        fn put<R>(cols: &[Column<R>], r: &mut R, name: &str, v: f64) {
            if let Some(c) = cols.iter().find(|c| c.name == name) {
                (c.set)(r, v)
            }
        }
        for (t, v) in Budget::TERMS.iter().zip(want.values()) {
            put(ENERGY_COLUMNS, &mut row, t.energy, v);
            put(EXTRAS_COLUMNS, row.extras.as_mut().unwrap(), t.energy, v);
            put(TANK_COLUMNS, row.tank.as_mut().unwrap(), t.energy, v);
            put(LES_COLUMNS, row.les.as_mut().unwrap(), t.energy, v);
            put(FACES_COLUMNS, row.faces.as_mut().unwrap(), t.energy, v);
        }
        assert_eq!(row.budget(), want);
    }

    /// The final energies are written with the ledger's mechanical terms under their names, in
    /// the closure's order, and read back (an older file without a term reads it as 0).
    #[test]
    fn final_energies_round_trip_with_the_ledger() {
        let f = FinalEnergies {
            t: 2.0,
            e_k: 0.5,
            e_p: -0.25,
            e_c: 1e-3,
            e_i: 0.125,
            budget: Budget {
                db: -0.1,
                wall: 0.01,
                delta: -0.02,
                ext: 0.03,
                ..Budget::default()
            },
            residual: 1e-6,
            residual_internal: -2e-6,
        };
        let s = serde_json::to_string(&f).unwrap();
        assert_eq!(
            s,
            "{\"t\":2.0,\"E_K\":0.5,\"E_P\":-0.25,\"E_C\":0.001,\"E_I\":0.125,\"dE_DB\":-0.1,\
             \"dE_wall\":0.01,\"dE_delta\":-0.02,\"dE_ext\":0.03,\"residual\":1e-6,\
             \"residual_internal\":-2e-6}"
        );
        assert_eq!(serde_json::from_str::<FinalEnergies>(&s).unwrap(), f);
        let old = s.replace(",\"dE_delta\":-0.02,\"dE_ext\":0.03", "");
        let back: FinalEnergies = serde_json::from_str(&old).unwrap();
        assert_eq!(
            (back.budget.delta, back.budget.ext, back.budget.db),
            (0.0, 0.0, -0.1)
        );
        assert!(serde_json::from_str::<FinalEnergies>("{\"t\":1.0}").is_err());
    }

    /// A row written through the column table and read back is the same row, with and without
    /// the decomposition, and the header is the table's.
    #[test]
    fn energy_rows_round_trip_through_the_column_table() {
        let dir = std::env::temp_dir().join(format!("sph-energy-records-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for with in [false, true] {
            let mut row = EnergyRow::default();
            for (k, c) in ENERGY_COLUMNS.iter().enumerate() {
                (c.set)(&mut row, 0.25 * k as f64 - 1.0 / 3.0);
            }
            if with {
                let mut d = DecompositionRow::default();
                for (k, c) in DECOMPOSITION_COLUMNS.iter().enumerate() {
                    (c.set)(&mut d, if c.integer { k as f64 } else { 1.5 + k as f64 });
                }
                row.decomposition = Some(d);
                row.held = Some(HeldRow { de_w: 0.125 });
                row.les = Some(LesRow {
                    de_sgs: -0.5,
                    p_sgs: -0.25,
                });
            }
            let g = Groups {
                held: with,
                les: with,
                ..Groups::default()
            };
            let header = EnergyRow::header(g, with);
            assert_eq!(header.len(), row.cells().len());
            let text: String = format!("{}\n{}\n", header.join(","), row.cells().join(","));
            let path = dir.join("energy.csv");
            std::fs::write(&path, text).unwrap();
            assert_eq!(EnergyRow::read(&path).unwrap(), vec![row]);
        }
        let _ = std::fs::remove_dir_all(dir);
    }
}
