//! The energy the liquid lost, split into physics and numerics (docs/theory.md §5.6): the
//! ledger's physical terms (the viscous dissipation, its wall part, and with the decomposition
//! its enstrophy and free-surface parts and the continuum value of the resolved field), against
//! its numerical terms (δ-SPH, the wall model's pressure work) and the time integration's
//! residual. Every run writes it in summary.json as `losses`, and a driven tank's last cycle
//! its own shares.

use super::summary::DecompositionSummary;
use crate::ledger::{Budget, Class};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The name of the time integration's share: −(the mechanical closure's residual energy).
pub const TIME_INTEGRATION: &str = "time_integration";

/// The name of what the conserving walls hold, ΔE_w (an exchange, neither physics nor numerics).
pub const HELD_BY_WALLS: &str = "held_by_walls";

/// What the liquid lost, by term, as energies (positive when the liquid lost energy to the
/// term, negative when the term put energy in).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Losses {
    /// Σ −ΔE_X over the ledger's physical terms: the viscous dissipation −ΔE_D+B, and with
    /// δ-LES-SPH the modelled sub-grid dissipation −ΔE_SGS.
    pub physical: f64,
    /// Σ |ΔE_X| over the numerical terms, plus the |residual energy| of the mechanical closure:
    /// the gross work of the scheme's own terms (one that puts energy in counts as much as one
    /// that takes it out).
    pub numerical: f64,
    /// numerical / (numerical + |physical|): 0 for a budget that is all physics, 1 for one that
    /// is all numerics; NaN (JSON null) when nothing was lost at all.
    pub numerical_share: f64,
    /// −ΔE_X of each term by its `lost_as` name, the ledger's order, then the time integration,
    /// then the parts of the viscous dissipation the decomposition finds (enstrophy,
    /// free_surface, continuum, particle_scale_excess).
    pub parts: Vec<(String, f64)>,
}

impl Losses {
    /// The split of the integrals `acc` (ΔE_X since the start) with the closure's residual
    /// energy `residual_energy` (residual × scale, eq. IV.33), the decomposition at the same
    /// time, where it was evaluated, and with conserving walls the energy they hold, ΔE_w
    /// (docs/theory.md §3.5): their pressure work less what they hold is what they took.
    pub fn new(
        acc: &Budget,
        residual_energy: f64,
        dec: Option<&DecompositionSummary>,
        held: Option<f64>,
    ) -> Self {
        let (mut physical, mut numerical) = (0.0, 0.0);
        let mut parts = Vec::new();
        let mut acc = *acc;
        if let Some(h) = held {
            acc.wall += h;
        }
        for (t, v) in Budget::TERMS.iter().zip(acc.values()) {
            if !t.written(v) {
                continue;
            }
            match t.class {
                Class::Physical | Class::Modelled => physical -= v,
                Class::Numerical => numerical += v.abs(),
                Class::PhysicalPart => {}
                Class::Exchange => continue,
            }
            // 0 − v: a term that is off is written 0, not −0
            parts.push((t.lost_as.to_string(), 0.0 - v));
        }
        numerical += residual_energy.abs();
        parts.push((TIME_INTEGRATION.to_string(), 0.0 - residual_energy));
        if let Some(h) = held {
            // an exchange: what the liquid gave the walls to hold
            parts.push((HELD_BY_WALLS.to_string(), h));
        }
        if let Some(d) = dec {
            // ΔE_D+B = ΔE_ω + ΔE_FS (IV.40); ΔE_DB_q the continuum value of the particles'
            // field (theory §7.4), the rest the SPH operator's particle-scale excess
            let db = acc.db;
            parts.extend(
                [
                    ("enstrophy", -d.de_omega),
                    ("free_surface", -d.de_fs_sub),
                    ("continuum", -d.de_db_q),
                    ("particle_scale_excess", -(db - d.de_db_q)),
                ]
                .into_iter()
                .filter(|(_, v)| v.is_finite())
                .map(|(k, v)| (k.to_string(), v)),
            );
        }
        Self {
            physical,
            numerical,
            numerical_share: share(numerical, physical),
            parts,
        }
    }

    /// The part named `name` (a term's `lost_as`, [`TIME_INTEGRATION`] or a decomposition part).
    pub fn part(&self, name: &str) -> Option<f64> {
        self.parts.iter().find(|(k, _)| k == name).map(|(_, v)| *v)
    }

    /// The numerical terms that are not zero, largest first, as "δ-SPH 3.200e0, wall pressure
    /// work -2.800e-1".
    pub fn numerical_words(&self) -> String {
        let mut num: Vec<(&str, f64)> = Budget::TERMS
            .iter()
            .filter(|t| t.class == Class::Numerical)
            .map(|t| t.lost_as)
            .chain([TIME_INTEGRATION])
            .filter_map(|k| self.part(k).map(|v| (k, v)))
            .filter(|(_, v)| *v != 0.0)
            .collect();
        num.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        num.iter()
            .map(|(k, v)| match *k {
                "delta_sph" => format!("δ-SPH {v:.3e}"),
                _ => format!("{} {v:.3e}", k.replace('_', " ")),
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// numerical / (numerical + |physical|), NaN for 0/0.
pub fn share(numerical: f64, physical: f64) -> f64 {
    let total = numerical + physical.abs();
    if total > 0.0 {
        numerical / total
    } else {
        f64::NAN
    }
}

fn nullable(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl Serialize for Losses {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("physical", &nullable(self.physical))?;
        m.serialize_entry("numerical", &nullable(self.numerical))?;
        m.serialize_entry("numerical_share", &nullable(self.numerical_share))?;
        for (k, v) in &self.parts {
            m.serialize_entry(k, &nullable(*v))?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for Losses {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut m = BTreeMap::<String, Option<f64>>::deserialize(d)?;
        let mut take = |k: &str| m.remove(k).flatten().unwrap_or(f64::NAN);
        let (physical, numerical, numerical_share) =
            (take("physical"), take("numerical"), take("numerical_share"));
        // the parts in the order they are written
        let order: Vec<&str> = Budget::TERMS
            .iter()
            .map(|t| t.lost_as)
            .chain([
                TIME_INTEGRATION,
                "enstrophy",
                "free_surface",
                "continuum",
                "particle_scale_excess",
            ])
            .collect();
        let rank = |k: &str| order.iter().position(|o| *o == k).unwrap_or(order.len());
        let mut parts: Vec<(String, f64)> = m
            .into_iter()
            .map(|(k, v)| (k, v.unwrap_or(f64::NAN)))
            .collect();
        parts.sort_by_key(|(k, _)| rank(k));
        Ok(Self {
            physical,
            numerical,
            numerical_share,
            parts,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The split takes each term from the ledger's class: −ΔE_D+B is physical, |ΔE_δ| +
    /// |ΔE_wall| + |residual| numerical; exchanges (the tank's work, ΔE_C) are neither.
    #[test]
    fn the_split_follows_the_ledger_and_reads_back() {
        let acc = Budget {
            db: -2.0,
            visc_wall: -0.5,
            wall: 0.25,
            c: 9.0,
            delta: -1.0,
            ext: 3.0,
            tank: 11.0,
            rig: 13.0,
            sgs: 0.0,
            faces: 0.0,
        };
        let l = Losses::new(&acc, 0.125, None, None);
        assert_eq!(l.physical, 2.0);
        assert_eq!(l.numerical, 0.25 + 1.0 + 0.125);
        assert_eq!(l.numerical_share, 1.375 / 3.375);
        assert_eq!(l.part("viscous_at_walls"), Some(0.5));
        assert_eq!(l.part("wall_pressure_work"), Some(-0.25));
        assert_eq!(l.part(TIME_INTEGRATION), Some(-0.125));
        assert_eq!(l.part("tank"), None);
        assert_eq!(
            l.numerical_words(),
            "δ-SPH 1.000e0, wall pressure work -2.500e-1, time integration -1.250e-1"
        );
        let text = serde_json::to_string(&l).unwrap();
        assert_eq!(serde_json::from_str::<Losses>(&text).unwrap(), l);
        assert!(share(0.0, 0.0).is_nan());
        // the closure's term is written, and counted with the physics, only where it is on
        assert_eq!(l.part("sub_grid"), None);
        let les = Losses::new(&Budget { sgs: -0.5, ..acc }, 0.125, None, None);
        assert_eq!(les.physical, 2.5);
        assert_eq!(les.part("sub_grid"), Some(0.5));
    }
}
