//! Case files (TOML): the schema, its validation, the initial-field formulas, the error locator
//! and the lattice builder. A case is a rectangular fluid block on a square lattice inside a box
//! whose sides are periodic, open, or no-slip/free-slip walls; initial velocity and pressure are
//! formulas of x, z and named constants. Density follows from the state equation ρ = ρ0 + p/c0²
//! and mass is m = ρ Δx².

mod build;
mod formula;
mod lattice;
mod locate;
mod schema;
mod size;
pub mod solids_3d;
mod tank;
pub mod tank_3d;
pub mod three_d;
mod validate;
mod validate_geometry;

pub use locate::closest;
pub use schema::*;
pub use tank::{RigSpec, RollRigSpec, SignalSpec, TankSpec};

use crate::domain::Domain;
use crate::integrator::TimeStepControl;
use crate::particles::State;
use crate::scheme::Scheme;
use std::path::Path;
use thiserror::Error;

/// Errors in a case, each naming the field (and formula/point where relevant).
#[derive(Debug, Error)]
pub enum CaseError {
    #[error("cannot read case file {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        path: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// An error of a field, located in the case file it came from.
    #[error("{path}:{line}:{column}: {error}")]
    At {
        path: String,
        line: usize,
        column: usize,
        error: Box<CaseError>,
    },
    #[error("`{field}` = {value}: {why}")]
    Invalid {
        field: String,
        value: String,
        why: String,
    },
    #[error("`{field}`: cannot parse formula \"{formula}\": {message}")]
    FormulaParse {
        field: String,
        formula: String,
        message: String,
    },
    #[error(
        "`{field}`: formula \"{formula}\" uses unknown name `{name}` (known: x, z, built-ins {builtins}, and [initial.constants])"
    )]
    FormulaUnknown {
        field: String,
        formula: String,
        name: String,
        builtins: String,
    },
    #[error("`{field}`: formula \"{formula}\" gives {value} at (x, z) = ({x}, {z})")]
    FormulaValue {
        field: String,
        formula: String,
        x: f64,
        z: f64,
        value: String,
    },
}

/// A TOML error of the case file `path` (its `text`) as a [`CaseError::Parse`] at its line and
/// column, with the nearest valid key suggested and the key named where a value has the wrong
/// type: the 2D and the 3D case files' parse errors.
pub(crate) fn parse_error(e: &toml::de::Error, text: &str, path: &str) -> CaseError {
    let (line, column) = e
        .span()
        .map(|s| locate::line_column(text, s.start))
        .unwrap_or((1, 1));
    let message = locate::with_suggestion(e.message().trim_end());
    // a field missing from the top level has the whole document as its span: no key
    let top_level = e.span().is_none_or(|s| s.start == 0);
    let keyless =
        message.starts_with("unknown field") || (message.starts_with("missing field") && top_level);
    let message = match e.span().and_then(|s| locate::key_at(text, s.start)) {
        // a value of the wrong type: name its key
        Some(key) if !keyless => {
            format!("`{key}`: {message}")
        }
        _ => message,
    };
    CaseError::Parse {
        path: path.to_string(),
        line,
        column,
        message,
    }
}

pub(crate) fn invalid(
    field: &str,
    value: impl std::fmt::Display,
    why: impl Into<String>,
) -> CaseError {
    CaseError::Invalid {
        field: field.to_string(),
        value: crate::text::shorten(&value.to_string()),
        why: crate::text::shorten(&why.into()),
    }
}

impl CaseError {
    /// The error with its field renamed by `names` (key → what the user set it with: a command's
    /// flag, a matrix file's key) and `advice` replacing text of the reason (a setting the
    /// command cannot reach, by what it can).
    pub fn renamed(self, names: &[(&str, &str)], advice: &[(&str, &str)]) -> Self {
        let rename = |f: String| {
            names
                .iter()
                .find(|(from, _)| *from == f)
                .map_or(f, |(_, to)| to.to_string())
        };
        match self {
            CaseError::Invalid { field, value, why } => CaseError::Invalid {
                field: rename(field),
                value,
                why: advice.iter().fold(why, |w, (from, to)| w.replace(from, to)),
            },
            CaseError::At { error, .. } if matches!(*error, CaseError::Invalid { .. }) => {
                error.renamed(names, advice)
            }
            other => other,
        }
    }
}

/// What a validated case builds.
pub struct Setup {
    pub scheme: Scheme,
    pub state: State,
    pub control: TimeStepControl,
}

/// Largest particle count a case may ask for.
pub const MAX_PARTICLES: usize = 50_000_000;
/// Largest number of time steps (the time-step floor is t_end / MAX_STEPS).
pub const MAX_STEPS: f64 = 1e9;

impl Case {
    /// Read, parse and check a case file: unknown keys are rejected with the closest valid key
    /// suggested; every error carries the file position of the offending key (or of its table
    /// when the key was left at its default); the initial-field formulas are evaluated at every
    /// particle so that a bad formula is reported before anything runs.
    pub fn from_file(path: &Path) -> Result<Self, CaseError> {
        let text = std::fs::read_to_string(path).map_err(|source| CaseError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml_named(&text, &path.display().to_string())
    }

    /// Parse and check a case from TOML text (`<text>` in positions).
    pub fn from_toml(text: &str) -> Result<Self, CaseError> {
        Self::from_toml_named(text, "<text>")
    }

    fn from_toml_named(text: &str, path: &str) -> Result<Self, CaseError> {
        let case: Case = toml::from_str(text).map_err(|e| parse_error(&e, text, path))?;
        case.check()
            .map_err(|e| locate::locate_error(e, text, path))?;
        Ok(case)
    }

    /// [`Case::validate`] plus the initial-field formulas compiled and evaluated at every particle
    /// (and the 1 % density rule of the sound speed, which needs the initial velocities).
    pub fn check(&self) -> Result<(), CaseError> {
        self.validate()?;
        self.particle_fields(|_, _, _, _, _| {})?;
        Ok(())
    }

    /// The case as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a case always serialises")
    }

    /// The domain of the case.
    pub fn domain(&self) -> Domain {
        let d = &self.domain;
        Domain {
            lo: [d.x[0], d.z[0]],
            hi: [d.x[1], d.z[1]],
            sides: [[d.x_min, d.x_max], [d.z_min, d.z_max]],
        }
    }

    /// Whether energy.csv has the extra columns (δ-SPH work, escapes): for cases with a
    /// `[walls]`, a `[delta_sph]` or a `[les]` table.
    pub fn has_extras(&self) -> bool {
        self.walls.is_some() || self.delta_sph.is_some() || self.les.is_some()
    }

    /// The optional column groups of the case's energy.csv.
    pub fn energy_groups(&self) -> crate::records::Groups {
        crate::records::Groups {
            extras: self.has_extras(),
            tank: self.has_tank(),
            held: self.has_held(),
            les: self.les.is_some(),
            faces: self.faces.is_some(),
        }
    }

    /// Whether the dummy walls have the conserving pressure pair (energy.csv then has ΔE_w).
    pub fn has_held(&self) -> bool {
        self.walls.as_ref().map(|w| w.pressure) == Some(WallPressure::Conserving)
    }

    /// Whether energy.csv has the tank's columns (a `[tank]` table).
    pub fn has_tank(&self) -> bool {
        self.tank.is_some()
    }

    /// Whether the case reads as SI units: gravity of the Earth's 9.81 m/s² (within 1 %) and a
    /// liquid's or a gas's density in kg/m³ (ρ0 between 0.1 and 20 000). A nondimensional case
    /// (g = ρ0 = 1) is not.
    pub fn is_si(&self) -> bool {
        let g = self.fluid.gravity[0].hypot(self.fluid.gravity[1]);
        (g / 9.81 - 1.0).abs() < 0.01 && (0.1..20_000.0).contains(&self.fluid.rho0)
    }

    /// Smoothing length h = (h/Δx) Δx.
    pub fn h(&self) -> f64 {
        self.particles.h_over_dx * self.particles.dx
    }
}
