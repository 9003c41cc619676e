//! The case-file schema (TOML): the tables `[domain]`, `[fluid]`, `[particles]`, `[initial]`,
//! `[time]`, `[health]`, the geometry (`[walls]`, `[[solids]]`, `[[regions]]`), δ-SPH
//! (`[delta_sph]`), the gauges (`[[probes]]`) and the case apps' own tables. Unknown keys are refused
//! (`deny_unknown_fields`).

use crate::analytic::InitKind;
use crate::domain::Side;
use crate::integrator::TimeStepControl;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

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
    /// [x_min, x_max] of the fluid block (a whole number of Δx); may be left out where
    /// `[[regions]]` give the fluid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub block_x: Option<[f64; 2]>,
    /// [z_min, z_max] of the fluid block (a whole number of Δx).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub block_z: Option<[f64; 2]>,
}

/// Which wall model the walls use (docs/theory.md §3.2, §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallModelKind {
    /// Mirrored ghosts of the box's flat walls (the paper's model).
    #[default]
    Mirror,
    /// Fixed dummy particles with extrapolated pressure (Adami et al. 2012): walls that the flow
    /// hits, solids of any polygonal shape.
    Dummy,
}

/// `[walls]`: the wall model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallsSpec {
    #[serde(default)]
    pub model: WallModelKind,
    /// Layers of dummy particles (default: enough to fill the kernel support, ⌈2h/Δx⌉).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layers: Option<usize>,
    /// The dummy particles' pressure pair: "extrapolated" (Adami's, the default) or
    /// "conserving" (docs/theory.md §3.5: its pressure work is zero by construction).
    #[serde(default, skip_serializing_if = "WallPressure::is_default")]
    pub pressure: WallPressure,
}

/// `[walls] pressure`: how the dummy particles push.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallPressure {
    /// The wall particles' pressure extrapolated from the fluid (Adami et al. 2012, eq. 27).
    #[default]
    Extrapolated,
    /// The mirror's pair on fixed particles: the fluid particle's own pressure and the mirror's
    /// normal velocity along the wall normal, so that the pair's pressure work is zero.
    Conserving,
}

impl WallPressure {
    fn is_default(&self) -> bool {
        *self == WallPressure::Extrapolated
    }
}

/// `[[solids]]`: a solid body (obstacle, sloped bottom, step) bounded by a closed polygon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolidSpec {
    pub name: String,
    /// The wall condition on its boundary: "no-slip" or "free-slip".
    pub wall: Side,
    /// Vertices [[x, z], …] in order (either orientation; the polygon is closed).
    pub polygon: Vec<[f64; 2]>,
}

/// `[[plates]]`: a thin plate (a baffle, a screen) from `from` to `to`, of no thickness in the
/// model (a real plate thinner than Δx): the fluid on each side sees only its own side's wall
/// particles and not the fluid on the other side (docs/theory.md §3.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateSpec {
    pub name: String,
    /// The wall condition on both faces: "no-slip" or "free-slip".
    pub wall: Side,
    pub from: [f64; 2],
    pub to: [f64; 2],
}

/// `[[regions]]`: a fluid region, a rectangle (`x`, `z`) or a polygon, with its own initial
/// fields where given (else those of `[initial]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polygon: Option<Vec<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p: Option<String>,
}

/// `[[probes]]`: a pressure and velocity gauge at a point (`at`), or a pressure gauge along a
/// wall segment (`segment`, its mean pressure), written to probes.csv at every energy row (or
/// at `time.probe_interval`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSpec {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segment: Option<[[f64; 2]; 2]>,
}

fn d_delta() -> f64 {
    0.1
}

/// `[delta_sph]`: δ-SPH density diffusion (docs/theory.md §0.4), off unless the table is given.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeltaSpec {
    /// δ of D_i = δ h c0 Σ_j ψ_ij·∇W V_j (0.1, Marrone et al. 2011).
    #[serde(default = "d_delta")]
    pub delta: f64,
}

/// `[faces]`: the tank's front and back faces, a gap `gap` apart across the 2D plane, as a
/// friction −λ u on the flow (docs/theory.md §3.6): λ from the oscillating flow between plates
/// at the angular frequency `omega` (0: steady, Hele-Shaw's 12ν/b²), off unless the table is
/// given. Its power is a term of the budget of its own (`dE_faces`, modelled dissipation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FacesSpec {
    /// The distance b between the faces (m).
    pub gap: f64,
    /// The flow's angular frequency ω (rad/s) that sets the layers' thickness (default 0).
    #[serde(default)]
    pub omega: f64,
}

/// `[les]`: the δ-LES-SPH closure (docs/theory.md §0.5), off unless the table is given: a
/// Smagorinsky eddy viscosity ν_T = (C_S l)² ‖D‖ with its own budget term, and a density
/// diffusion whose coefficient comes from the same strain rate (in place of `[delta_sph]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LesSpec {
    /// The Smagorinsky constant C_S of ν_T = (C_S l)² ‖D‖ (0.12).
    #[serde(default = "d_les_cs")]
    pub c_s: f64,
    /// C_δ of the diffusion coefficient δ_i = (C_δ l)² ‖D‖/(c0 h) (1.5).
    #[serde(default = "d_les_cdelta")]
    pub c_delta: f64,
    /// The filter length l in smoothing lengths (2: the kernel's radius).
    #[serde(default = "d_les_filter")]
    pub filter: f64,
    /// The largest α_i = K ν_T/(c0 h) and δ_i a particle may take (0.2).
    #[serde(default = "d_les_cap")]
    pub cap: f64,
}

fn d_les_cs() -> f64 {
    0.12
}
fn d_les_cdelta() -> f64 {
    1.5
}
fn d_les_filter() -> f64 {
    2.0
}
fn d_les_cap() -> f64 {
    0.2
}

/// `[packing]`: a damped settling of the particles under gravity before t = 0, so that the run
/// starts in the scheme's own equilibrium (docs/theory.md §4.4); off unless the table is given.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PackingSpec {
    /// τ of the velocity damping u ← u e^{−Δt/τ} (default ½ √(D/|g|), D the fluid's extent
    /// along gravity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_time: Option<f64>,
    /// The longest settling (default 40 √(D/|g|)); a settling that reaches it without meeting
    /// the tolerance is reported as not converged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_time: Option<f64>,
    /// Stop once E_K ≤ tolerance × M |g| D (M the fluid's mass), after at least 2τ.
    #[serde(default = "d_packing_tolerance")]
    pub tolerance: f64,
    /// The largest displacement allowed, in Δx: a settling that moves a particle further was not
    /// a start at rest (a column with a free side collapses) and is refused.
    #[serde(default = "d_packing_displacement")]
    pub max_displacement: f64,
}

fn d_packing_tolerance() -> f64 {
    1e-8
}
fn d_packing_displacement() -> f64 {
    1.0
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

/// `[time]`: end time, output intervals and Courant numbers (docs/theory.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    pub t_end: f64,
    /// Interval between rows of energy.csv.
    pub energy_interval: f64,
    /// Interval between VTU snapshots (0 = only the first and last).
    #[serde(default)]
    pub snapshot_interval: f64,
    /// Interval between rows of probes.csv (default: with the energy rows). The gauges are read
    /// at the end of the first step past each multiple, so the time step is not shortened for
    /// them (0: every step); each row carries its own time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe_interval: Option<f64>,
    #[serde(default = "d_ca")]
    pub courant_acoustic: f64,
    #[serde(default = "d_cv")]
    pub courant_viscous: f64,
    #[serde(default = "d_cf")]
    pub courant_force: f64,
}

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
fn d_budget() -> f64 {
    0.01
}
fn d_numerical_share() -> f64 {
    0.5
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
    /// Mach limit max|u|/c0 (docs/theory.md §4.1: raise c0 above 0.1).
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
    /// Limit of the energy the flow has gained, (E_K + ΔE_P + ΔE_C − ΔE_ext − E_M0)/scale, at an
    /// energy row: what the flow holds beyond its start and the work put in; the dissipation
    /// cannot make it positive, so a gain is the wall model's or δ-SPH's (default 1 %).
    #[serde(default = "d_budget")]
    pub max_energy_gain: f64,
    #[serde(default = "d_warn")]
    pub on_energy_gain: Action,
    /// Limit of |residual| (the budget's closure, eq. IV.33) at an energy row: beyond it the time
    /// step does not resolve the flow or the motion (default 1 %).
    #[serde(default = "d_budget")]
    pub max_residual: f64,
    #[serde(default = "d_warn")]
    pub on_residual: Action,
    /// Limit of the numerical share of the energy lost by the end of the run, numerical /
    /// (numerical + physical) (docs/theory.md §5.6): beyond it the scheme's own terms (δ-SPH, the
    /// wall model's pressure work, the time integration) outweigh the physical dissipation
    /// (default 0.5: they exceed it). Checked once, at the end: `warn` or `ignore`.
    #[serde(default = "d_numerical_share")]
    pub max_numerical_share: f64,
    #[serde(default = "d_warn")]
    pub on_numerical: Action,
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
            max_energy_gain: d_budget(),
            on_energy_gain: Action::Warn,
            max_residual: d_budget(),
            on_residual: Action::Warn,
            max_numerical_share: d_numerical_share(),
            on_numerical: Action::Warn,
        }
    }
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
    pub walls: Option<WallsSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub solids: Vec<SolidSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plates: Vec<PlateSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub regions: Vec<RegionSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta_sph: Option<DeltaSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub les: Option<LesSpec>,
    /// `[faces]`: the friction of the tank's front and back faces on the 2D flow.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub faces: Option<FacesSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub packing: Option<PackingSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<ProbeSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub standing_wave: Option<StandingWaveMeta>,
    /// `[tank]`: a moving tank (docs/theory.md §10), or a fixed one whose loads are written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tank: Option<crate::case::TankSpec>,
}

/// `[standing_wave]`: the paper's parameters of a standing-wave case (metadata for the reference
/// solution and the reports; the physics is fully given by the other tables). The table is the
/// case's, its meaning the app's (`apps::standing_wave`), which writes and reads it.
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
