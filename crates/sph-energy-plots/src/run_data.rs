//! What a finished standing-wave run left behind, read back (case, summary, energy rows, the
//! linear reference), and the helpers the report and the plots share.

use crate::plots::{Line, LinePlot, line_plot, with_suffix};
use sph_energy::apps::standing_wave::StandingWaveMeta;
use sph_energy::case::Case;
use sph_energy::records::{EnergyRow, REFERENCE_COLUMNS, ReferenceRow, Summary, read_rows};
use std::path::{Path, PathBuf};
use thiserror::Error;

#[derive(Debug, Error)]
pub enum ReportError {
    #[error("{path}: {message}")]
    Input { path: String, message: String },
    #[error("plot {path}: {message}")]
    Plot { path: String, message: String },
    #[error("writing {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

pub(crate) fn input(path: &Path, message: impl std::fmt::Display) -> ReportError {
    ReportError::Input {
        path: path.display().to_string(),
        message: message.to_string(),
    }
}

/// Everything a finished standing-wave run left behind.
pub struct RunData {
    pub dir: PathBuf,
    pub case: Case,
    pub meta: StandingWaveMeta,
    pub summary: Summary,
    pub energy: Vec<EnergyRow>,
    pub reference: Option<Vec<ReferenceRow>>,
}

/// A quantity of an energy row.
pub(crate) type Of = fn(&EnergyRow) -> f64;

/// A decomposition quantity of an energy row (NaN where the row has none).
macro_rules! dec {
    ($field:ident) => {
        |r: &sph_energy::records::EnergyRow| r.decomposition.map_or(f64::NAN, |d| d.$field)
    };
}

impl RunData {
    pub fn load(dir: &Path) -> Result<Self, ReportError> {
        let case = Case::from_file(&dir.join("case.toml")).map_err(|e| input(dir, e))?;
        let meta = case.standing_wave.clone().ok_or_else(|| {
            input(
                dir,
                "not a standing-wave run (case.toml has no [standing_wave])",
            )
        })?;
        let sp = dir.join("summary.json");
        let text = std::fs::read_to_string(&sp).map_err(|e| input(&sp, e))?;
        let summary: Summary = serde_json::from_str(&text).map_err(|e| input(&sp, e))?;
        let ep = dir.join("energy.csv");
        let energy = EnergyRow::read(&ep).map_err(|e| input(&ep, e))?;
        let reference = read_rows(&dir.join("reference.csv"), REFERENCE_COLUMNS).ok();
        Ok(Self {
            dir: dir.to_path_buf(),
            case,
            meta,
            summary,
            energy,
            reference,
        })
    }

    /// (t/T_lin, quantity × scale).
    pub(crate) fn scaled(&self, of: Of, scale: f64) -> Vec<(f64, f64)> {
        self.energy
            .iter()
            .map(|r| (r.t / self.meta.t_lin, of(r) * scale))
            .collect()
    }

    /// (t/T_lin, quantity/E_M0).
    pub(crate) fn normalised(&self, of: Of) -> Vec<(f64, f64)> {
        self.scaled(of, 1.0 / self.summary.e_m0)
    }

    pub(crate) fn reference_series(&self, of: fn(&ReferenceRow) -> f64) -> Vec<(f64, f64)> {
        self.reference
            .iter()
            .flatten()
            .map(|r| (r.t / self.meta.t_lin, of(r)))
            .collect()
    }

    pub(crate) fn last(&self, of: Of) -> f64 {
        self.energy.last().map_or(f64::NAN, of)
    }

    /// One row of Table I and its parts (all divided by E_M0).
    pub fn table_row(&self) -> TableRow {
        let e0 = self.summary.e_m0;
        let de_db = self.last(|r| r.de_db) / e0;
        let de_omega = self.last(dec!(de_omega)) / e0;
        let de_fs_mls = self.last(dec!(de_fs_mls)) / e0;
        let de_fs_sub = self.last(dec!(de_fs_sub)) / e0;
        let ref_last = self.reference.as_ref().and_then(|r| r.last());
        let ref_omega = ref_last.map_or(f64::NAN, |r| r.de_omega);
        let ref_em = ref_last.map_or(f64::NAN, |r| r.e_m);
        TableRow {
            re: self.meta.re,
            eps: self.meta.eps,
            resolution: self.meta.resolution,
            t_f: self.summary.t_end / self.meta.t_lin,
            q: 1.0 + de_db,
            e_m: self.last(|r| r.e_m) / e0,
            e_c: self.last(|r| r.e_c) / e0,
            residual: self.last(|r| r.residual),
            de_omega,
            share: de_omega / de_db,
            fs_mismatch: (de_fs_mls - de_fs_sub).abs() / de_fs_sub.abs(),
            ref_de_omega: ref_omega,
            ref_share: ref_omega / (ref_em - 1.0),
            wall_seconds: self.summary.wall_seconds,
        }
    }
}

/// Table I quantities of one run.
#[derive(Debug, Clone, Copy)]
pub struct TableRow {
    pub re: f64,
    pub eps: f64,
    pub resolution: usize,
    pub t_f: f64,
    /// [E_M0 - |ΔE_{D+B}(t_f)|]/E_M0 (the paper's Table I quantity, docs/theory.md §5.5).
    pub q: f64,
    pub e_m: f64,
    pub e_c: f64,
    pub residual: f64,
    pub de_omega: f64,
    pub share: f64,
    pub fs_mismatch: f64,
    pub ref_de_omega: f64,
    pub ref_share: f64,
    pub wall_seconds: f64,
}

pub(crate) fn plot(stem: &Path, p: &LinePlot) -> Result<PathBuf, ReportError> {
    line_plot(stem, p).map_err(|message| ReportError::Plot {
        path: stem.display().to_string(),
        message,
    })?;
    Ok(with_suffix(stem, "png"))
}

pub(crate) fn line(
    label: impl Into<String>,
    points: Vec<(f64, f64)>,
    color: usize,
    dashed: bool,
) -> Line {
    Line {
        label: label.into(),
        points,
        color,
        dashed,
        markers: false,
    }
}

pub(crate) use dec;
