//! The paper's viscous standing wave (§V) as a case app: its parameters and initial fields
//! (IC-N and IC-I, docs/theory.md §8–§9), its linear reference series (`reference.csv`), the
//! paper's final times t_f and its Table I.

use super::{AppError, CaseApp};
use crate::analytic::{self, DampedMode, InitKind, Method, RootError, reference};
use crate::case::{
    Case, CaseError, DomainSpec, FluidSpec, HealthSpec, InitialSpec, ParticleSpec, TimeSpec,
    invalid,
};
use crate::domain::Side;
use crate::integrator::TimeStepControl;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;

pub use crate::case::StandingWaveMeta;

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
    /// c0 in √(gH) (default 10, docs/theory.md §4.1).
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

    /// The case (docs/theory.md §8): L = H = 1, periodic in x, no-slip bottom at z = -1, flat surface at
    /// z = 0, compressible hydrostatic pressure plus the dynamic pressure of the chosen start.
    pub fn case(&self) -> Result<Case, CaseError> {
        self.check()?;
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
            None => default_t_final_over_t_lin(self.re, k)
                .map_err(|e| invalid("--re", self.re, e.to_string()))?,
        };
        let dx = depth / self.resolution as f64;
        let mut constants = BTreeMap::new();
        constants.insert("A".to_string(), amp);
        constants.insert("k".to_string(), k);
        constants.insert("H".to_string(), depth);
        let (u, w, p) = self.initial_fields(&mode, k, depth, g, &mut constants);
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
                block_x: Some([0.0, 1.0]),
                block_z: Some([-depth, 0.0]),
            },
            initial: InitialSpec { u, w, p, constants },
            time: TimeSpec {
                t_end: t_end_over * t_lin,
                energy_interval: t_lin / self.energy_per_t_lin,
                snapshot_interval: self.snapshot_every_t_lin * t_lin,
                probe_interval: None,
                courant_acoustic: self.control.courant_acoustic,
                courant_viscous: self.control.courant_viscous,
                courant_force: self.control.courant_force,
            },
            health: HealthSpec::default(),
            walls: None,
            solids: Vec::new(),
            plates: Vec::new(),
            regions: Vec::new(),
            delta_sph: None,
            les: None,
            faces: None,
            packing: None,
            probes: Vec::new(),
            standing_wave: Some(StandingWaveMeta {
                re: self.re,
                eps: self.eps,
                resolution: self.resolution,
                init: self.init,
                t_lin,
            }),
            tank: None,
        };
        case.validate()?;
        Ok(case)
    }

    /// The parameters' ranges (errors name the command's flags).
    fn check(&self) -> Result<(), CaseError> {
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
        Ok(())
    }

    /// The initial (u, w, p) formulas of the chosen start, IC-N or IC-I (docs/theory.md §9.3),
    /// on the compressible hydrostatic state; the constants they use go into `constants`.
    fn initial_fields(
        &self,
        mode: &DampedMode,
        k: f64,
        depth: f64,
        g: f64,
        constants: &mut BTreeMap<String, f64>,
    ) -> (String, String, String) {
        // compressible hydrostatic state of the linear state equation (docs/theory.md §8.1)
        let hydro = "rho0*c0^2*(exp(-g*z/c0^2) - 1)";
        match self.init {
            InitKind::NormalMode => {
                constants.insert("omega_d".into(), mode.omega_d);
                constants.insert("gamma".into(), mode.gamma);
                constants.insert("m_r".into(), mode.m_r);
                constants.insert("m_i".into(), mode.m_i);
                // IC-N, docs/theory.md §9.3 (ζ = z)
                (
                    "A*(-omega_d*exp(k*z) + 2*nu*k*exp(m_r*z)*(m_r*sin(m_i*z) + m_i*cos(m_i*z)))*sin(k*x)".to_string(),
                    "A*(omega_d*exp(k*z) - 2*nu*k^2*exp(m_r*z)*sin(m_i*z))*cos(k*x)".to_string(),
                    format!("{hydro} + rho0*A*(2*omega_d/k)*(gamma - nu*k^2)*exp(k*z)*cos(k*x)"),
                )
            }
            InitKind::Irrotational => {
                constants.insert("omega0".into(), (g * k * (k * depth).tanh()).sqrt());
                // IC-I, docs/theory.md §9.3 (y = z + H)
                (
                    "-A*omega0*cosh(k*(z + H))/sinh(k*H)*sin(k*x)".to_string(),
                    "A*omega0*sinh(k*(z + H))/sinh(k*H)*cos(k*x)".to_string(),
                    format!(
                        "{hydro} + 2*mu*A*omega0*k*cosh(k*(z + H))/(cosh(k*H)*tanh(k*H))*cos(k*x)"
                    ),
                )
            }
        }
    }
}

/// The paper's final times t_f/T_lin for its five Reynolds numbers (Table I).
pub fn paper_t_final_over_t_lin(re: f64) -> Option<f64> {
    const TABLE: [(f64, f64); 5] = [
        (125.0, 2.4),
        (250.0, 4.0),
        (500.0, 6.4),
        (1000.0, 12.0),
        (2000.0, 20.0),
    ];
    TABLE
        .iter()
        .find(|(r, _)| (r - re).abs() < 1e-9 * re)
        .map(|&(_, t)| t)
}

/// Default end time in T_lin: the paper's t_f for its five Reynolds numbers, elsewhere the time
/// at which the linear E_M has fallen to 1 % of E_M0 (envelope e^{-2γt}, deep-water root).
pub fn default_t_final_over_t_lin(re: f64, kh: f64) -> Result<f64, RootError> {
    if let Some(t) = paper_t_final_over_t_lin(re) {
        return Ok(t);
    }
    let mode = analytic::deep_water_mode(1.0 / re, 1.0, kh)?;
    Ok((100f64).ln() / (2.0 * mode.gamma) / analytic::t_lin(1.0, kh, 1.0))
}

/// The paper's Table I, [E_M0 - |ΔE_D+B(t_f)|]/E_M0 (rows Re = 125 … 2000, columns
/// ε = 0.1 … 0.4).
pub fn paper_table1(re: f64, eps: f64) -> Option<f64> {
    const RE: [f64; 5] = [125.0, 250.0, 500.0, 1000.0, 2000.0];
    const EPS: [f64; 4] = [0.1, 0.2, 0.3, 0.4];
    const T: [[f64; 4]; 5] = [
        [1e-4, 1.2e-3, 3.2e-3, 6.4e-3],
        [1.9e-3, 3.0e-3, 5.2e-3, 8.1e-3],
        [7.2e-3, 7.8e-3, 1.1e-2, 1.7e-2],
        [5.6e-3, 6.3e-3, 7.6e-3, 1.1e-2],
        [6.4e-3, 1.1e-2, 1.1e-2, 7.1e-3],
    ];
    let i = RE.iter().position(|&r| (r - re).abs() < 1e-9)?;
    let j = EPS.iter().position(|&e| (e - eps).abs() < 1e-9)?;
    Some(T[i][j])
}

/// The linear viscous reference of a standing-wave case on the energy rows' time grid
/// (`reference.csv`: t, E_K, E_P, E_M, dE_omega, dE_FS, energies divided by E_M0): the exact mode
/// evolution (method 1) for IC-N, the Chebyshev solution (method 2) for IC-I.
pub fn write_reference(case: &Case, meta: &StandingWaveMeta, path: &Path) -> Result<(), AppError> {
    let dt = case.time.energy_interval;
    let steps = (case.time.t_end / dt + 1e-9).floor() as usize;
    let method = match meta.init {
        InitKind::NormalMode => Method::Laplace,
        InitKind::Irrotational => Method::Chebyshev,
    };
    let kh = 2.0 * PI;
    let series = reference(meta.re, kh, meta.init, method, dt, steps)?;
    crate::records::write_reference(&series, path).map_err(|source| AppError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// The standing wave's hook for the run driver.
pub struct App;

impl CaseApp for App {
    fn name(&self) -> &'static str {
        "standing_wave"
    }

    fn owns(&self, case: &Case) -> bool {
        case.standing_wave.is_some()
    }

    fn on_start(&self, case: &Case, dir: &Path) -> Result<(), AppError> {
        match &case.standing_wave {
            Some(meta) => write_reference(case, meta, &dir.join("reference.csv")),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_final_times_and_table() {
        // the tables are transcriptions (what the report compares runs with); here only their
        // lookup: every cell of the matrix is found by its (Re, ε), nothing else is
        for re in [125.0, 250.0, 500.0, 1000.0, 2000.0] {
            assert!(paper_t_final_over_t_lin(re).is_some());
            for eps in [0.1, 0.2, 0.3, 0.4] {
                assert!(paper_table1(re, eps).is_some());
            }
        }
        assert_eq!(paper_t_final_over_t_lin(300.0), None);
        assert_eq!(paper_table1(2000.0, 0.5), None);
        // elsewhere: the time at which linear theory has 1 % of E_M0 left
        let t = default_t_final_over_t_lin(300.0, 2.0 * PI).unwrap();
        let mode = analytic::deep_water_mode(1.0 / 300.0, 1.0, 2.0 * PI).unwrap();
        let t_abs = t * analytic::t_lin(1.0, 2.0 * PI, 1.0);
        assert!(((-2.0 * mode.gamma * t_abs).exp() - 0.01).abs() < 1e-12);
    }
}
