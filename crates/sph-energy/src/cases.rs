//! Case files (TOML) and the paper's standing-wave case (paper §V; spec `methods.md` §8).
//!
//! A case is a rectangular fluid block on a square lattice inside a box whose sides are periodic,
//! open, or no-slip/free-slip walls; initial velocity and pressure are formulas of x, z and named
//! constants. Density follows from the state equation ρ = ρ0 + p/c0² and mass is m = ρ Δx².

use crate::analytic::{self, DampedMode};
use crate::boundary::{Domain, Side};
use crate::integrator::TimeStepControl;
use crate::kernel::WendlandC2;
use crate::particles::Vec2;
use crate::particles::{Accumulators, State};
use crate::scheme::{Physics, Scheme};
use exmex::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::f64::consts::PI;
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

fn invalid(field: &str, value: impl std::fmt::Display, why: impl Into<String>) -> CaseError {
    CaseError::Invalid {
        field: field.to_string(),
        value: value.to_string(),
        why: why.into(),
    }
}

/// `[domain]`: the box and its sides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    /// [x_min, x_max] of the box.
    pub x: [f64; 2],
    /// [z_min, z_max] of the box.
    pub z: [f64; 2],
    pub x_min: Side,
    pub x_max: Side,
    pub z_min: Side,
    pub z_max: Side,
}

/// `[fluid]`: material and body force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSpec {
    /// Reference density ρ0.
    pub rho0: f64,
    /// Speed of sound c0.
    pub c0: f64,
    /// Kinematic viscosity ν (μ = ρ0 ν).
    pub nu: f64,
    /// Body force per unit mass (g_x, g_z), e.g. [0, -9.81].
    pub gravity: [f64; 2],
}

fn default_h_over_dx() -> f64 {
    2.8
}

/// `[particles]`: the lattice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    /// Lattice spacing Δx.
    pub dx: f64,
    /// h/Δx (default 2.8, the paper's value).
    #[serde(default = "default_h_over_dx")]
    pub h_over_dx: f64,
    /// [x_min, x_max] of the fluid block (a whole number of Δx).
    pub block_x: [f64; 2],
    /// [z_min, z_max] of the fluid block (a whole number of Δx).
    pub block_z: [f64; 2],
}

fn zero_formula() -> String {
    "0".to_string()
}

/// `[initial]`: initial velocity and pressure as formulas of x, z and named constants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    #[serde(default = "zero_formula")]
    pub u: String,
    #[serde(default = "zero_formula")]
    pub w: String,
    #[serde(default = "zero_formula")]
    pub p: String,
    #[serde(default)]
    pub constants: BTreeMap<String, f64>,
}

fn d_ca() -> f64 {
    TimeStepControl::default().courant_acoustic
}
fn d_cv() -> f64 {
    TimeStepControl::default().courant_viscous
}
fn d_cf() -> f64 {
    TimeStepControl::default().courant_force
}

/// `[time]`: end time, output intervals and Courant numbers (spec §4.3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    pub t_end: f64,
    /// Interval between rows of energy.csv.
    pub energy_interval: f64,
    /// Interval between VTU snapshots (0 = only the first and last).
    #[serde(default)]
    pub snapshot_interval: f64,
    #[serde(default = "d_ca")]
    pub courant_acoustic: f64,
    #[serde(default = "d_cv")]
    pub courant_viscous: f64,
    #[serde(default = "d_cf")]
    pub courant_force: f64,
}

pub use crate::analytic::InitKind;

/// What a run does when a health limit is crossed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Action {
    /// Carry on without a message.
    Ignore,
    /// Print a warning (once per kind of violation) and record it in summary.json.
    Warn,
    /// Stop: write the last good snapshot and a checkpoint, exit non-zero.
    Stop,
}

fn d_max_mach() -> f64 {
    0.1
}
fn d_max_rho_dev() -> f64 {
    0.05
}
fn d_warn() -> Action {
    Action::Warn
}
fn d_stop() -> Action {
    Action::Stop
}
fn d_true() -> bool {
    true
}

/// `[health]`: limits checked after every step (non-finite values always stop the run).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HealthSpec {
    /// Mach limit max|u|/c0 (spec §4.1: raise c0 above 0.1).
    #[serde(default = "d_max_mach")]
    pub max_mach: f64,
    /// Limit of max|ρ - ρ0|/ρ0 (the paper designs for 1 %; default 5 %).
    #[serde(default = "d_max_rho_dev")]
    pub max_density_deviation: f64,
    #[serde(default = "d_warn")]
    pub on_mach: Action,
    #[serde(default = "d_warn")]
    pub on_density: Action,
    /// A particle outside the box along an axis that is not periodic (through a wall, or out of
    /// an open side).
    #[serde(default = "d_stop")]
    pub on_escape: Action,
    /// Check c0 against the 1 % density rule before running.
    #[serde(default = "d_true")]
    pub check_sound_speed: bool,
}

impl Default for HealthSpec {
    fn default() -> Self {
        Self {
            max_mach: d_max_mach(),
            max_density_deviation: d_max_rho_dev(),
            on_mach: Action::Warn,
            on_density: Action::Warn,
            on_escape: Action::Stop,
            check_sound_speed: true,
        }
    }
}

/// `[standing_wave]`: the paper's parameters of a standing-wave case (metadata for the reference
/// solution and the reports; the physics is fully given by the other tables).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StandingWaveMeta {
    pub re: f64,
    pub eps: f64,
    /// H/Δx.
    pub resolution: usize,
    pub init: InitKind,
    /// T_lin = 2π/√(gk tanh kH).
    pub t_lin: f64,
}

/// A complete case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub domain: DomainSpec,
    pub fluid: FluidSpec,
    pub particles: ParticleSpec,
    pub initial: InitialSpec,
    pub time: TimeSpec,
    #[serde(default)]
    pub health: HealthSpec,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub standing_wave: Option<StandingWaveMeta>,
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
const MAX_ROWS: f64 = 1e7;
const MAX_SNAPSHOTS: f64 = 1e5;

const BUILTINS: [&str; 7] = ["rho0", "c0", "nu", "mu", "g", "dx", "h"];

/// A compiled initial-field formula.
struct Formula<'a> {
    field: &'a str,
    text: &'a str,
    expr: FlatEx<f64>,
    /// For each variable of `expr` (alphabetical): None = x, Some(None) = z, or a constant.
    slots: Vec<Slot>,
}

#[derive(Clone, Copy)]
enum Slot {
    X,
    Z,
    Value(f64),
}

impl<'a> Formula<'a> {
    fn compile(
        field: &'a str,
        text: &'a str,
        names: &BTreeMap<String, f64>,
    ) -> Result<Self, CaseError> {
        let expr = exmex::parse::<f64>(text).map_err(|e| {
            let sci = text.as_bytes().windows(3).any(|w| {
                w[0].is_ascii_digit()
                    && (w[1] == b'e' || w[1] == b'E')
                    && (w[2].is_ascii_digit() || w[2] == b'-' || w[2] == b'+')
            });
            let hint = if sci {
                " (numbers in scientific notation are not understood inside formulas: \
                 name the value in [initial.constants])"
            } else {
                ""
            };
            CaseError::FormulaParse {
                field: field.to_string(),
                formula: text.to_string(),
                message: format!("{e}{hint}"),
            }
        })?;
        let mut slots = Vec::new();
        for name in expr.var_names() {
            slots.push(match name.as_str() {
                "x" => Slot::X,
                "z" => Slot::Z,
                other => match names.get(other) {
                    Some(v) => Slot::Value(*v),
                    None => {
                        return Err(CaseError::FormulaUnknown {
                            field: field.to_string(),
                            formula: text.to_string(),
                            name: other.to_string(),
                            builtins: BUILTINS.join(", "),
                        });
                    }
                },
            });
        }
        Ok(Self {
            field,
            text,
            expr,
            slots,
        })
    }

    fn eval(&self, x: f64, z: f64, vars: &mut Vec<f64>) -> Result<f64, CaseError> {
        vars.clear();
        vars.extend(self.slots.iter().map(|s| match s {
            Slot::X => x,
            Slot::Z => z,
            Slot::Value(v) => *v,
        }));
        let err = |value: String| CaseError::FormulaValue {
            field: self.field.to_string(),
            formula: self.text.to_string(),
            x,
            z,
            value,
        };
        match self.expr.eval(vars) {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => Err(err(v.to_string())),
            Err(e) => Err(err(format!("an error ({e})"))),
        }
    }
}

/// Number of lattice cells of size `dx` in `range`, which must be a whole number.
fn lattice_count(field: &str, range: [f64; 2], dx: f64) -> Result<usize, CaseError> {
    let len = range[1] - range[0];
    if !(len.is_finite() && len > 0.0) {
        return Err(invalid(
            field,
            format!("{range:?}"),
            "must be [min, max] with min < max",
        ));
    }
    let n = (len / dx).round();
    if n < 1.0 || ((n * dx - len).abs() > 1e-9 * len) {
        return Err(invalid(
            field,
            format!("{range:?}"),
            format!("length {len} is not a whole number of particles.dx = {dx}"),
        ));
    }
    Ok(n as usize)
}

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
        let case: Case = toml::from_str(text).map_err(|e| {
            let (line, column) = e
                .span()
                .map(|s| line_column(text, s.start))
                .unwrap_or((1, 1));
            let message = with_suggestion(e.message().trim_end());
            let message = match e.span().and_then(|s| key_at(text, s.start)) {
                // a value of the wrong type: name its key
                Some(key) if !message.starts_with("unknown field") => {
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
        })?;
        case.check().map_err(|e| locate_error(e, text, path))?;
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

    /// Smoothing length h = (h/Δx) Δx.
    pub fn h(&self) -> f64 {
        self.particles.h_over_dx * self.particles.dx
    }

    /// Check every field for physical meaning.
    pub fn validate(&self) -> Result<(), CaseError> {
        let pos = |field: &str, v: f64| -> Result<(), CaseError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(field, v, "must be a positive finite number"))
            }
        };
        if self.name.trim().is_empty()
            || self
                .name
                .chars()
                .any(|c| c == '/' || c == '\\' || c.is_control())
        {
            return Err(invalid(
                "name",
                format!("{:?}", self.name),
                "must be a non-empty name without path separators",
            ));
        }
        let f = &self.fluid;
        pos("fluid.rho0", f.rho0)?;
        pos("fluid.c0", f.c0)?;
        if !(f.nu.is_finite() && f.nu >= 0.0) {
            return Err(invalid("fluid.nu", f.nu, "must be ≥ 0 and finite"));
        }
        if !(f.gravity[0].is_finite() && f.gravity[1].is_finite()) {
            return Err(invalid(
                "fluid.gravity",
                format!("{:?}", f.gravity),
                "must be finite",
            ));
        }
        let p = &self.particles;
        pos("particles.dx", p.dx)?;
        if !(p.h_over_dx.is_finite() && (1.0..=5.0).contains(&p.h_over_dx)) {
            return Err(invalid(
                "particles.h_over_dx",
                p.h_over_dx,
                "must lie in [1, 5] (the paper uses 2.8)",
            ));
        }
        let d = &self.domain;
        for (axis, name, range, sides) in [
            (0, "x", d.x, [d.x_min, d.x_max]),
            (1, "z", d.z, [d.z_min, d.z_max]),
        ] {
            if !(range[0].is_finite() && range[1].is_finite() && range[0] < range[1]) {
                return Err(invalid(
                    &format!("domain.{name}"),
                    format!("{range:?}"),
                    "must be [min, max] with min < max",
                ));
            }
            if (sides[0] == Side::Periodic) != (sides[1] == Side::Periodic) {
                return Err(invalid(
                    &format!("domain.{name}_min/{name}_max"),
                    format!("{:?}/{:?}", sides[0], sides[1]),
                    "a periodic axis must be periodic on both sides",
                ));
            }
            let block = if axis == 0 { p.block_x } else { p.block_z };
            let bfield = if axis == 0 {
                "particles.block_x"
            } else {
                "particles.block_z"
            };
            lattice_count(bfield, block, p.dx)?;
            let tol = 1e-9 * (range[1] - range[0]);
            if sides[0] == Side::Periodic {
                if (block[0] - range[0]).abs() > tol || (block[1] - range[1]).abs() > tol {
                    return Err(invalid(
                        bfield,
                        format!("{block:?}"),
                        format!(
                            "along the periodic axis {name} the block must fill domain.{name} = {range:?}"
                        ),
                    ));
                }
                if range[1] - range[0] < 3.0 * 2.0 * self.h() {
                    return Err(invalid(
                        &format!("domain.{name}"),
                        format!("{range:?}"),
                        format!(
                            "a periodic length must be at least 3 kernel supports (3 × 2h = {})",
                            6.0 * self.h()
                        ),
                    ));
                }
            }
            if sides[0].is_wall() && block[0] < range[0] - tol {
                return Err(invalid(
                    bfield,
                    format!("{block:?}"),
                    format!("the fluid block crosses the wall at {name} = {}", range[0]),
                ));
            }
            if sides[1].is_wall() && block[1] > range[1] + tol {
                return Err(invalid(
                    bfield,
                    format!("{block:?}"),
                    format!("the fluid block crosses the wall at {name} = {}", range[1]),
                ));
            }
            if block[0] < range[0] - tol || block[1] > range[1] + tol {
                return Err(invalid(
                    bfield,
                    format!("{block:?}"),
                    format!("the fluid block lies outside the box domain.{name} = {range:?}"),
                ));
            }
        }
        let t = &self.time;
        pos("time.t_end", t.t_end)?;
        pos("time.energy_interval", t.energy_interval)?;
        if !(t.snapshot_interval.is_finite() && t.snapshot_interval >= 0.0) {
            return Err(invalid(
                "time.snapshot_interval",
                t.snapshot_interval,
                "must be ≥ 0 (0: first and last only)",
            ));
        }
        for (field, v, max) in [
            ("time.courant_acoustic", t.courant_acoustic, 2.4),
            ("time.courant_viscous", t.courant_viscous, 0.16),
            ("time.courant_force", t.courant_force, 1.0),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= max) {
                return Err(invalid(
                    field,
                    v,
                    format!("must lie in (0, {max}] (RK4 stability limit, spec §4.3)"),
                ));
            }
        }
        let n = self.particle_count();
        if n > MAX_PARTICLES {
            return Err(invalid(
                "particles.dx",
                p.dx,
                format!(
                    "gives {n} particles, above the limit of {MAX_PARTICLES} (about 1 KB each)"
                ),
            ));
        }
        // time-step floor: the rule of spec §4.3 without the velocity and force limits is an
        // upper bound of Δt; refuse cases that would need more than MAX_STEPS steps.
        let h = self.h();
        let mut dt_bound = t.courant_acoustic * h / f.c0;
        let mut limit = "acoustic limit C_a h/c0";
        if f.nu > 0.0 && t.courant_viscous * h * h / f.nu < dt_bound {
            dt_bound = t.courant_viscous * h * h / f.nu;
            limit = "viscous limit C_ν h²/ν";
        }
        if t.t_end / dt_bound > MAX_STEPS {
            return Err(invalid(
                "time.t_end",
                t.t_end,
                format!(
                    "needs more than {MAX_STEPS:e} steps: the time step is at most {dt_bound:.3e} \
                     ({limit}), below the floor t_end/{MAX_STEPS:e}"
                ),
            ));
        }
        if t.t_end / t.energy_interval > MAX_ROWS {
            return Err(invalid(
                "time.energy_interval",
                t.energy_interval,
                format!(
                    "gives more than {MAX_ROWS:e} energy rows to t_end = {}",
                    t.t_end
                ),
            ));
        }
        if t.snapshot_interval > 0.0 && t.t_end / t.snapshot_interval > MAX_SNAPSHOTS {
            return Err(invalid(
                "time.snapshot_interval",
                t.snapshot_interval,
                format!(
                    "gives more than {MAX_SNAPSHOTS:e} snapshots to t_end = {}",
                    t.t_end
                ),
            ));
        }
        let hl = &self.health;
        if !(hl.max_mach.is_finite() && hl.max_mach > 0.0) {
            return Err(invalid(
                "health.max_mach",
                hl.max_mach,
                "must be a positive number",
            ));
        }
        if !(hl.max_density_deviation.is_finite() && hl.max_density_deviation > 0.0) {
            return Err(invalid(
                "health.max_density_deviation",
                hl.max_density_deviation,
                "must be a positive number",
            ));
        }
        for name in self.initial.constants.keys() {
            if name == "x" || name == "z" || BUILTINS.contains(&name.as_str()) {
                return Err(invalid(
                    &format!("initial.constants.{name}"),
                    name,
                    "is a reserved name (x, z and the built-ins)",
                ));
            }
        }
        Ok(())
    }

    /// Values of the built-in names and constants available to formulas.
    fn formula_names(&self) -> BTreeMap<String, f64> {
        let f = &self.fluid;
        let mut m = self.initial.constants.clone();
        let g = (f.gravity[0] * f.gravity[0] + f.gravity[1] * f.gravity[1]).sqrt();
        for (k, v) in [
            ("rho0", f.rho0),
            ("c0", f.c0),
            ("nu", f.nu),
            ("mu", f.rho0 * f.nu),
            ("g", g),
            ("dx", self.particles.dx),
            ("h", self.h()),
        ] {
            m.insert(k.to_string(), v);
        }
        m
    }

    /// Compile the initial-field formulas and call `f(x, z, u, w, p)` at every lattice point (rows
    /// from the top down, so that ids run along the surface first); then check the sound speed
    /// against the paper's 1 % density rule with the initial velocities.
    fn particle_fields(&self, mut f: impl FnMut(f64, f64, f64, f64, f64)) -> Result<(), CaseError> {
        let fl = &self.fluid;
        let p = &self.particles;
        let names = self.formula_names();
        let fu = Formula::compile("initial.u", &self.initial.u, &names)?;
        let fw = Formula::compile("initial.w", &self.initial.w, &names)?;
        let fp = Formula::compile("initial.p", &self.initial.p, &names)?;
        let nx = lattice_count("particles.block_x", p.block_x, p.dx)?;
        let nz = lattice_count("particles.block_z", p.block_z, p.dx)?;
        let mut vars = Vec::new();
        let mut u_max = 0.0f64;
        for j in 0..nz {
            let z = p.block_z[1] - (j as f64 + 0.5) * p.dx;
            for i in 0..nx {
                let x = p.block_x[0] + (i as f64 + 0.5) * p.dx;
                let u = fu.eval(x, z, &mut vars)?;
                let w = fw.eval(x, z, &mut vars)?;
                let pr = fp.eval(x, z, &mut vars)?;
                // ρ = ρ0 + p/c0²   (paper II.2)
                let r = fl.rho0 + pr / (fl.c0 * fl.c0);
                if r <= 0.0 {
                    return Err(CaseError::FormulaValue {
                        field: "initial.p".into(),
                        formula: self.initial.p.clone(),
                        x,
                        z,
                        value: format!("p = {pr}, a non-positive density {r}"),
                    });
                }
                u_max = u_max.max((u * u + w * w).sqrt());
                f(x, z, u, w, pr);
            }
        }
        if self.health.check_sound_speed {
            // c0 ≥ 10 max(U_max, √(Δp_max/ρ0))   (spec §4.1: density variation below 1 % of ρ0,
            // paper §IV), Δp_max = ρ0 |g_a| × the fluid height along each non-periodic axis a.
            let d = &self.domain;
            let height = [
                if d.x_min == Side::Periodic {
                    0.0
                } else {
                    p.block_x[1] - p.block_x[0]
                },
                if d.z_min == Side::Periodic {
                    0.0
                } else {
                    p.block_z[1] - p.block_z[0]
                },
            ];
            let dp = fl.rho0 * (fl.gravity[0].abs() * height[0] + fl.gravity[1].abs() * height[1]);
            let u_static = (dp / fl.rho0).sqrt();
            let c_min = 10.0 * u_max.max(u_static);
            if fl.c0 < c_min * (1.0 - 1e-9) {
                return Err(invalid(
                    "fluid.c0",
                    fl.c0,
                    format!(
                        "too small for the 1 % density rule (spec §4.1): c0 must be at least \
                         10 max(U_max, √(Δp_max/ρ0)) = {c_min:.6} (U_max = {u_max:.6} from the \
                         initial velocity, √(Δp_max/ρ0) = {u_static:.6} from gravity over the fluid \
                         height); set `health.check_sound_speed = false` to run anyway"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Validate and build the scheme and the initial particles.
    pub fn build(&self) -> Result<Setup, CaseError> {
        self.validate()?;
        let f = &self.fluid;
        let p = &self.particles;
        let n = self.particle_count();
        let mut pos: Vec<Vec2> = Vec::with_capacity(n);
        let mut vel: Vec<Vec2> = Vec::with_capacity(n);
        let mut rho = Vec::with_capacity(n);
        let mut mass = Vec::with_capacity(n);
        let vol = p.dx * p.dx;
        self.particle_fields(|x, z, u, w, pr| {
            // ρ = ρ0 + p/c0² (paper II.2); m = ρ Δx² (spec §8)
            let r = f.rho0 + pr / (f.c0 * f.c0);
            pos.push([x, z]);
            vel.push([u, w]);
            rho.push(r);
            mass.push(r * vol);
        })?;
        let state = State {
            id: (0..n as u64).collect(),
            e: vec![0.0; n],
            pos,
            vel,
            rho,
            mass,
            t: 0.0,
            acc: Accumulators::default(),
        };
        let physics = Physics {
            rho0: f.rho0,
            c0: f.c0,
            mu: f.rho0 * f.nu,
            gravity: f.gravity,
        };
        let scheme = Scheme::new(WendlandC2::new(self.h(), 2), physics, self.domain());
        let t = &self.time;
        Ok(Setup {
            scheme,
            state,
            control: TimeStepControl {
                courant_acoustic: t.courant_acoustic,
                courant_viscous: t.courant_viscous,
                courant_force: t.courant_force,
            },
        })
    }

    /// Number of fluid particles of the lattice (0 if the block is malformed).
    pub fn particle_count(&self) -> usize {
        let p = &self.particles;
        match (
            lattice_count("particles.block_x", p.block_x, p.dx),
            lattice_count("particles.block_z", p.block_z, p.dx),
        ) {
            (Ok(nx), Ok(nz)) => nx.saturating_mul(nz),
            _ => 0,
        }
    }
}

/// Parameters of the paper's viscous standing wave (§V) in units H = g = ρ0 = 1.
#[derive(Debug, Clone, PartialEq)]
pub struct StandingWave {
    pub re: f64,
    pub eps: f64,
    /// H/Δx.
    pub resolution: usize,
    pub init: InitKind,
    /// End time in T_lin (default: the paper's t_f for that Re).
    pub t_end_over_t_lin: Option<f64>,
    /// c0 in √(gH) (default 10, spec §4.1).
    pub c0: f64,
    pub h_over_dx: f64,
    /// Energy rows per T_lin (default 100).
    pub energy_per_t_lin: f64,
    /// Snapshot interval in T_lin (default 0.25).
    pub snapshot_every_t_lin: f64,
    pub control: TimeStepControl,
}

impl StandingWave {
    pub fn new(re: f64, eps: f64, resolution: usize) -> Self {
        Self {
            re,
            eps,
            resolution,
            init: InitKind::NormalMode,
            t_end_over_t_lin: None,
            c0: 10.0,
            h_over_dx: 2.8,
            energy_per_t_lin: 100.0,
            snapshot_every_t_lin: 0.25,
            control: TimeStepControl::default(),
        }
    }

    /// The case (spec §8): L = H = 1, periodic in x, no-slip bottom at z = -1, flat surface at
    /// z = 0, compressible hydrostatic pressure plus the dynamic pressure of the chosen start.
    pub fn case(&self) -> Result<Case, CaseError> {
        if !(self.re.is_finite() && self.re > 0.0) {
            return Err(invalid("--re", self.re, "must be a positive number"));
        }
        if !(self.eps.is_finite() && self.eps > 0.0 && self.eps <= 1.0) {
            return Err(invalid("--eps", self.eps, "must lie in (0, 1] (ε = 2A/L)"));
        }
        if self.resolution < 20 {
            return Err(invalid(
                "--resolution",
                self.resolution,
                "H/Δx must be at least 20 (a periodic length of 3 kernel supports)",
            ));
        }
        let (depth, g, rho0): (f64, f64, f64) = (1.0, 1.0, 1.0);
        let k = 2.0 * PI; // kH = 2π, L = H
        let nu = depth * (g * depth).sqrt() / self.re; // Re = H√(gH)/ν   (paper §V)
        let amp = self.eps * 1.0 / 2.0; // ε = 2A/L
        let t_lin = analytic::t_lin(g, k, depth);
        let mode: DampedMode = analytic::deep_water_mode(nu, g, k)
            .map_err(|e| invalid("--re", self.re, e.to_string()))?;
        let t_end_over = match self.t_end_over_t_lin {
            Some(t) if t.is_finite() && t > 0.0 => t,
            Some(t) => return Err(invalid("--t-end", t, "must be a positive number of T_lin")),
            None => analytic::default_t_final_over_t_lin(self.re, k)
                .map_err(|e| invalid("--re", self.re, e.to_string()))?,
        };
        let dx = depth / self.resolution as f64;
        let mut constants = BTreeMap::new();
        constants.insert("A".to_string(), amp);
        constants.insert("k".to_string(), k);
        constants.insert("H".to_string(), depth);
        // compressible hydrostatic state of the linear state equation (spec §8.1)
        let hydro = "rho0*c0^2*(exp(-g*z/c0^2) - 1)";
        let (u, w, p) = match self.init {
            InitKind::NormalMode => {
                constants.insert("omega_d".into(), mode.omega_d);
                constants.insert("gamma".into(), mode.gamma);
                constants.insert("m_r".into(), mode.m_r);
                constants.insert("m_i".into(), mode.m_i);
                // IC-N, spec linear-reference.md §3 (ζ = z)
                (
                    "A*(-omega_d*exp(k*z) + 2*nu*k*exp(m_r*z)*(m_r*sin(m_i*z) + m_i*cos(m_i*z)))*sin(k*x)".to_string(),
                    "A*(omega_d*exp(k*z) - 2*nu*k^2*exp(m_r*z)*sin(m_i*z))*cos(k*x)".to_string(),
                    format!("{hydro} + rho0*A*(2*omega_d/k)*(gamma - nu*k^2)*exp(k*z)*cos(k*x)"),
                )
            }
            InitKind::Irrotational => {
                constants.insert("omega0".into(), (g * k * (k * depth).tanh()).sqrt());
                // IC-I, spec linear-reference.md §3 (y = z + H)
                (
                    "-A*omega0*cosh(k*(z + H))/sinh(k*H)*sin(k*x)".to_string(),
                    "A*omega0*sinh(k*(z + H))/sinh(k*H)*cos(k*x)".to_string(),
                    format!(
                        "{hydro} + 2*mu*A*omega0*k*cosh(k*(z + H))/(cosh(k*H)*tanh(k*H))*cos(k*x)"
                    ),
                )
            }
        };
        let init_name = match self.init {
            InitKind::NormalMode => "",
            InitKind::Irrotational => "-irrotational",
        };
        let case = Case {
            name: format!(
                "standing-wave-Re{}-eps{}-N{}{}",
                self.re, self.eps, self.resolution, init_name
            ),
            description: format!(
                "Viscous standing wave of Colagrossi, Bouscasse & Souto-Iglesias §V: Re = {}, ε = {}, H/Δx = {}, units H = g = ρ0 = 1",
                self.re, self.eps, self.resolution
            ),
            domain: DomainSpec {
                x: [0.0, 1.0],
                z: [-depth, 0.5],
                x_min: Side::Periodic,
                x_max: Side::Periodic,
                z_min: Side::NoSlip,
                z_max: Side::Open,
            },
            fluid: FluidSpec {
                rho0,
                c0: self.c0 * (g * depth).sqrt(),
                nu,
                gravity: [0.0, -g],
            },
            particles: ParticleSpec {
                dx,
                h_over_dx: self.h_over_dx,
                block_x: [0.0, 1.0],
                block_z: [-depth, 0.0],
            },
            initial: InitialSpec { u, w, p, constants },
            time: TimeSpec {
                t_end: t_end_over * t_lin,
                energy_interval: t_lin / self.energy_per_t_lin,
                snapshot_interval: self.snapshot_every_t_lin * t_lin,
                courant_acoustic: self.control.courant_acoustic,
                courant_viscous: self.control.courant_viscous,
                courant_force: self.control.courant_force,
            },
            health: HealthSpec::default(),
            standing_wave: Some(StandingWaveMeta {
                re: self.re,
                eps: self.eps,
                resolution: self.resolution,
                init: self.init,
                t_lin,
            }),
        };
        case.validate()?;
        Ok(case)
    }
}

/// (line, column), both from 1, of byte `offset` of `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Append "did you mean `k`?" to serde's "unknown field/variant `x`, expected one of …".
fn with_suggestion(message: &str) -> String {
    let Some(rest) = message
        .find("unknown field `")
        .map(|i| &message[i + 15..])
        .or_else(|| {
            message
                .find("unknown variant `")
                .map(|i| &message[i + 17..])
        })
    else {
        return message.to_string();
    };
    let Some(end) = rest.find('`') else {
        return message.to_string();
    };
    let given = &rest[..end];
    let Some(exp) = rest.find("expected") else {
        return message.to_string();
    };
    let candidates: Vec<&str> = rest[exp..].split('`').skip(1).step_by(2).collect();
    match closest(given, &candidates) {
        Some(best) => format!("{message}; did you mean `{best}`?"),
        None => message.to_string(),
    }
}

/// The candidate closest to `given` (Damerau–Levenshtein, case-insensitive), if close enough to
/// be a plausible typo.
pub fn closest<'a>(given: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let g = given.to_lowercase();
    candidates
        .iter()
        .map(|c| (strsim::damerau_levenshtein(&g, &c.to_lowercase()), *c))
        .filter(|(d, c)| *d <= (c.len().max(given.len()) / 2).max(1))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// The dotted key (`particles.dx`) whose value holds byte `offset`, if the text parses as TOML.
fn key_at(text: &str, offset: usize) -> Option<String> {
    fn walk(table: &toml::de::DeTable, offset: usize, path: &mut Vec<String>) -> bool {
        for (k, v) in table.iter() {
            let (ks, vs) = (k.span(), v.span());
            if (ks.start..vs.end.max(ks.end)).contains(&offset) || vs.contains(&offset) {
                path.push(k.get_ref().to_string());
                if let toml::de::DeValue::Table(t) = v.get_ref() {
                    walk(t, offset, path);
                }
                return true;
            }
        }
        for (k, v) in table.iter() {
            if let toml::de::DeValue::Table(t) = v.get_ref() {
                path.push(k.get_ref().to_string());
                if walk(t, offset, path) {
                    return true;
                }
                path.pop();
            }
        }
        false
    }
    let doc = toml::de::DeTable::parse(text).ok()?;
    let mut path = Vec::new();
    walk(doc.get_ref(), offset, &mut path).then(|| path.join("."))
}

/// The field named by an error (`particles.dx`, `initial.u`, ...), if it is a case-file key.
fn error_field(e: &CaseError) -> Option<&str> {
    match e {
        CaseError::Invalid { field, .. }
        | CaseError::FormulaParse { field, .. }
        | CaseError::FormulaUnknown { field, .. }
        | CaseError::FormulaValue { field, .. } => Some(field),
        _ => None,
    }
}

/// Attach the file position of the field an error names: the key if the file has it, else the
/// nearest enclosing table that it has.
fn locate_error(e: CaseError, text: &str, path: &str) -> CaseError {
    let Some(field) = error_field(&e) else {
        return e;
    };
    let Ok(doc) = toml::de::DeTable::parse(text) else {
        return e;
    };
    // "domain.x_min/x_max" → "domain.x_min"
    let key = field.split('/').next().unwrap_or(field);
    let mut table = doc.get_ref();
    let mut span = None;
    for part in key.split('.') {
        let Some((k, v)) = table.iter().find(|(k, _)| k.get_ref().as_ref() == part) else {
            break;
        };
        span = Some(k.span());
        match v.get_ref() {
            toml::de::DeValue::Table(t) => table = t,
            _ => break,
        }
    }
    let (line, column) = span.map_or((1, 1), |s| line_column(text, s.start));
    CaseError::At {
        path: path.to_string(),
        line,
        column,
        error: Box::new(e),
    }
}
