//! `summary.json`: what a finished run reports, its final energies with the ledger's terms.

use crate::ledger::Budget;
use serde::{Deserialize, Serialize};

/// Summary of a finished run (summary.json).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Summary {
    pub name: String,
    pub status: String,
    #[serde(rename = "E_M0")]
    pub e_m0: f64,
    /// Energy that normalises the residuals: the largest of E_M0 and the energy exchanged
    /// (docs/theory.md §5.2).
    pub energy_scale: f64,
    pub particles: usize,
    pub steps: u64,
    pub rhs_evaluations: u64,
    pub pair_interactions: u64,
    pub mean_neighbours: f64,
    pub t_end: f64,
    pub wall_seconds: f64,
    pub threads: usize,
    pub particle_steps_per_second: f64,
    pub pair_interactions_per_second: f64,
    pub max_abs_residual: f64,
    pub max_abs_residual_internal: f64,
    pub max_mach: f64,
    pub max_density_deviation: f64,
    pub min_dt: f64,
    pub max_dt: f64,
    /// The last energy row.
    pub final_energies: FinalEnergies,
    /// The dissipation decomposition at the end (absent when it was switched off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decomposition: Option<DecompositionSummary>,
    /// Health warnings (the first of each kind, see `[health]`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// A moving tank's figures (absent without `[tank]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tank: Option<TankSummary>,
    /// The energy lost by the end, physical against numerical (docs/theory.md §5.6); absent in
    /// summaries of older runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub losses: Option<super::Losses>,
    /// What the packing did before t = 0 (absent without `[packing]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub packing: Option<crate::packing::PackingReport>,
    /// A run over the ranks of a domain decomposition: their count, the imbalance, the halo and
    /// the communication time (absent for one process).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ranks: Option<crate::integrator::dist::DecompositionReport>,
}

/// What a moving tank did over a run (docs/theory.md §10), from the rows of energy.csv.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct TankSummary {
    /// ∫P_tank dt, the work the tank did on the liquid.
    #[serde(rename = "W_tank")]
    pub w_tank: f64,
    /// ∫P_ext dt, the work of the tank frame's body force.
    #[serde(rename = "dE_ext")]
    pub de_ext: f64,
    /// The structure's energy change and the work of its external force and damper (rig).
    #[serde(rename = "dE_rig")]
    pub de_rig: f64,
    #[serde(rename = "W_rig")]
    pub w_rig: f64,
    /// max |residual_lab| over the rows, the lab-frame closure (eq. 10.5, 10.8).
    pub max_abs_residual_lab: f64,
    /// The last whole period of a harmonic drive, where the run lasts one and its energy rows
    /// resolve it (at least 20 a period; its start interpolated between rows).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub last_cycle: Option<CycleSummary>,
}

/// One period of a harmonic drive: the energy the tank put in and what the liquid dissipated,
/// and the equivalent linear damper.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct CycleSummary {
    /// The driven degree of freedom: "surge", "heave" or "roll".
    pub dof: String,
    pub t_start: f64,
    pub t_end: f64,
    /// W_tank(t_end) − W_tank(t_start): the energy the tank put in over the period.
    pub work_in: f64,
    /// −Δ(dE_DB + dE_wall + dE_delta): the energy the liquid dissipated (the wall and δ-SPH
    /// terms with it) over the period.
    pub dissipated: f64,
    /// ΔE_M,lab + ΔE_C over the period (0 in a periodic state).
    pub stored: f64,
    /// Of `dissipated`: the physical part (−ΔE_D+B over the period) and the gross numerical
    /// terms (|ΔE_δ| + |ΔE_wall| + |Δ residual energy| over the period), and
    /// numerical/(numerical + physical) (docs/theory.md §5.6); NaN in summaries of older runs.
    #[serde(default = "nan", with = "nullable")]
    pub physical: f64,
    #[serde(default = "nan", with = "nullable")]
    pub numerical: f64,
    #[serde(default = "nan", with = "nullable")]
    pub numerical_share: f64,
    /// c_eq = work_in/(π ω A²): the linear damper (force per velocity, or moment per angular
    /// velocity for roll) that takes the same energy per cycle at the drive's amplitude A
    /// (`null` for a zero amplitude).
    #[serde(with = "nullable")]
    pub c_eq: f64,
}

/// Final values of the decomposition.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Default)]
pub struct DecompositionSummary {
    #[serde(rename = "dE_omega", with = "nullable")]
    pub de_omega: f64,
    #[serde(rename = "dE_FS_mls", with = "nullable")]
    pub de_fs_mls: f64,
    #[serde(rename = "dE_FS_sub", with = "nullable")]
    pub de_fs_sub: f64,
    /// dE_omega / dE_DB.
    #[serde(default = "nan", with = "nullable")]
    pub enstrophy_share: f64,
    /// |dE_FS_mls - dE_FS_sub| / |dE_FS_sub|.
    #[serde(default = "nan", with = "nullable")]
    pub fs_mismatch: f64,
    /// The second-order forms (theory §7.3); NaN in summaries of older runs.
    #[serde(rename = "dE_omega_q", default = "nan", with = "nullable")]
    pub de_omega_q: f64,
    #[serde(rename = "dE_FS_q", default = "nan", with = "nullable")]
    pub de_fs_q: f64,
    #[serde(rename = "dE_FS_sub_q", default = "nan", with = "nullable")]
    pub de_fs_sub_q: f64,
    #[serde(rename = "dE_B_q", default = "nan", with = "nullable")]
    pub de_b_q: f64,
    /// dE_omega_q / dE_DB.
    #[serde(default = "nan", with = "nullable")]
    pub enstrophy_share_q: f64,
    /// |dE_FS_q - dE_FS_sub_q| / |dE_FS_sub_q| (dE_FS_sub_q = dE_DB - dE_omega_q - dE_B_q).
    #[serde(default = "nan", with = "nullable")]
    pub fs_mismatch_q: f64,
    /// ∫P_DB_q dt, the continuum dissipation of the particles' field (theory §7.4).
    #[serde(rename = "dE_DB_q", default = "nan", with = "nullable")]
    pub de_db_q: f64,
    /// (|dE_DB| - |dE_DB_q|) / |dE_DB_q|: how much more the scheme dissipates than the continuum
    /// dissipation of its own field (the SPH viscous operator's own error), the part of
    /// fs_mismatch_q that no surface integral can remove.
    #[serde(default = "nan", with = "nullable")]
    pub dissipation_excess_q: f64,
    /// |dE_FS_q - (dE_DB_q - dE_omega_q - dE_B_q)| / |dE_DB_q - dE_omega_q - dE_B_q|: the surface
    /// integral against its volume form, the quadrature error of the surface term alone.
    #[serde(default = "nan", with = "nullable")]
    pub fs_closure_q: f64,
}

fn nan() -> f64 {
    f64::NAN
}

/// A ratio that may be undefined (0/0: no dissipation to share, no amplitude to divide by):
/// written as JSON `null`, read back as NaN, so a summary always reads back.
pub mod nullable {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// The energies at the end of a run (raw, not normalised), with the ledger's mechanical terms:
/// what closes the budget from these values, E_K + E_P + E_C − Σ ΔE_X = E_M0 (+ residual ×
/// scale; eq. IV.33). Written as `t, E_K, E_P, E_C, E_I`, each mechanical term under its name
/// (`dE_DB, dE_wall, dE_delta, dE_ext`), `residual, residual_internal`; a term missing from an
/// older file reads as 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FinalEnergies {
    pub t: f64,
    pub e_k: f64,
    pub e_p: f64,
    pub e_c: f64,
    pub e_i: f64,
    /// The ledger's terms; only the mechanical ones are written.
    pub budget: Budget,
    pub residual: f64,
    pub residual_internal: f64,
}

impl FinalEnergies {
    const STATE: [&'static str; 5] = ["t", "E_K", "E_P", "E_C", "E_I"];
    const RESIDUALS: [&'static str; 2] = ["residual", "residual_internal"];

    fn state(&self) -> [f64; 5] {
        [self.t, self.e_k, self.e_p, self.e_c, self.e_i]
    }
}

impl Serialize for FinalEnergies {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(None)?;
        for (k, v) in Self::STATE.iter().zip(self.state()) {
            m.serialize_entry(k, &v)?;
        }
        for (term, v) in Budget::TERMS.iter().zip(self.budget.values()) {
            if term.mechanical && term.written(v) {
                m.serialize_entry(term.energy, &v)?;
            }
        }
        for (k, v) in Self::RESIDUALS
            .iter()
            .zip([self.residual, self.residual_internal])
        {
            m.serialize_entry(k, &v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for FinalEnergies {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        // a NaN is written as null (serde_json): read back as NaN
        let map = std::collections::BTreeMap::<String, Option<f64>>::deserialize(d)?;
        let get = |k: &str| map.get(k).map(|v| v.unwrap_or(f64::NAN));
        let need = |k: &str| get(k).ok_or_else(|| D::Error::custom(format!("missing field `{k}`")));
        let [t, e_k, e_p, e_c, e_i] = Self::STATE.map(need);
        let mut budget = [0.0; Budget::TERMS.len()];
        for (term, v) in Budget::TERMS.iter().zip(&mut budget) {
            if term.mechanical {
                *v = get(term.energy).unwrap_or(0.0);
            }
        }
        Ok(Self {
            t: t?,
            e_k: e_k?,
            e_p: e_p?,
            e_c: e_c?,
            e_i: e_i?,
            budget: Budget::from_values(budget),
            residual: need("residual")?,
            residual_internal: need("residual_internal")?,
        })
    }
}
