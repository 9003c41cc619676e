//! The `[tank]` table of a case file (docs/theory.md §10): the tank's prescribed motion or its
//! structure, checked against the rest of the case and turned into the [`Tank`] of `motion`.

use super::{CaseError, invalid};
use crate::motion::{Drive, Rig, Signal, Spline, Tank};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

fn zero() -> f64 {
    0.0
}

/// `[tank.rig]`: the tank on a linear spring–mass in sway (a tuned liquid damper on its
/// structure): m_s Ẍ + c_s Ẋ + k_s X = F_x^fluid + F^ext(t)   (eq. 10.6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigSpec {
    /// Structure mass m_s (the tank's own mass included, the liquid's not).
    pub mass: f64,
    /// Spring stiffness k_s.
    pub stiffness: f64,
    /// Structural damping c_s (default 0).
    #[serde(default = "zero")]
    pub damping: f64,
    /// Initial displacement X(0) (default 0).
    #[serde(default = "zero")]
    pub x0: f64,
    /// Initial velocity Ẋ(0) (default 0); the liquid starts with it (at rest in the tank).
    #[serde(default = "zero")]
    pub v0: f64,
    /// External force on the structure F^ext(t) (default none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<SignalSpec>,
}

/// `[tank]`: the tank's motion and what it feels. The columns of the tank (force, moment,
/// powers) join energy.csv whenever the table is given, a fixed tank included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TankSpec {
    /// The tank's reference point O in tank coordinates: surge and heave move it, roll turns
    /// the tank about it, the moment is taken about it (default [0, 0]).
    #[serde(default)]
    pub pivot: [f64; 2],
    /// x_O(t) − x_O(0) in the lab.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surge: Option<SignalSpec>,
    /// z_O(t) − z_O(0) in the lab.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heave: Option<SignalSpec>,
    /// θ(t) in radians, positive from x towards z (anticlockwise with z up).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roll: Option<SignalSpec>,
    /// The tank on a sway spring–mass instead of a prescribed motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig: Option<RigSpec>,
}

impl TankSpec {
    /// The first harmonic prescribed motion (surge, heave, roll in that order): its degree of
    /// freedom, amplitude and period.
    pub fn harmonic_drive(&self) -> Option<(&'static str, f64, f64)> {
        [
            ("surge", &self.surge),
            ("heave", &self.heave),
            ("roll", &self.roll),
        ]
        .into_iter()
        .find_map(|(dof, s)| {
            let s = s.as_ref()?;
            Some((dof, s.amplitude?, s.period?))
        })
    }
}

/// A prescribed signal: `amplitude` and `period` (with `phase`, `ramp`), or `series`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalSpec {
    /// s(t) = A r(t) sin(2π t/T + φ).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period: Option<f64>,
    /// φ in radians (default 0).
    #[serde(default = "zero")]
    pub phase: f64,
    /// Ramp time T_r: r = τ − sin(2πτ)/2π, τ = t/T_r, for t < T_r, 1 after (default 0: no
    /// ramp); position, velocity and acceleration are continuous.
    #[serde(default = "zero")]
    pub ramp: f64,
    /// [[t, s], …] with t increasing, from t ≤ 0 to t ≥ t_end (instead of a harmonic), through
    /// a natural cubic spline: its slope at the first point is the tank's velocity there (start
    /// the series with two equal values to start from near rest).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series: Option<Vec<[f64; 2]>>,
}

impl SignalSpec {
    /// The signal (after [`SignalSpec::validate`]).
    pub fn build(&self, field: &str) -> Result<Signal, CaseError> {
        match (&self.series, self.amplitude, self.period) {
            (Some(pts), None, None) => Ok(Signal::Series(Spline::new(pts))),
            (None, Some(a), Some(p)) => {
                Ok(Signal::harmonic(a, 2.0 * PI / p, self.phase, self.ramp))
            }
            _ => Err(invalid(
                field,
                "(given)",
                "give either `amplitude` and `period`, or `series`",
            )),
        }
    }

    /// The signal's fields: finite, a positive period, a series ordered over [0, t_end].
    pub fn validate(&self, field: &str, t_end: f64) -> Result<(), CaseError> {
        self.build(field)?;
        let finite = |v: f64, k: &str| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(invalid(&format!("{field}.{k}"), v, "must be finite"))
            }
        };
        finite(self.phase, "phase")?;
        if !(self.ramp.is_finite() && self.ramp >= 0.0) {
            return Err(invalid(&format!("{field}.ramp"), self.ramp, "must be ≥ 0"));
        }
        if let Some(a) = self.amplitude {
            finite(a, "amplitude")?;
        }
        if let Some(p) = self.period
            && !(p.is_finite() && p > 0.0)
        {
            return Err(invalid(
                &format!("{field}.period"),
                p,
                "must be a positive number",
            ));
        }
        if let Some(pts) = &self.series {
            let f = format!("{field}.series");
            // a series is the motion itself: a ramp or a phase would be silently ignored
            for (k, v) in [("ramp", self.ramp), ("phase", self.phase)] {
                if v != 0.0 {
                    return Err(invalid(
                        &format!("{field}.{k}"),
                        v,
                        "applies to a harmonic (amplitude, period) only; a series gives the \
                         motion point by point (ramp or shift it there)",
                    ));
                }
            }
            if pts.len() < 2 {
                return Err(invalid(&f, pts.len(), "needs at least two points [t, s]"));
            }
            for (k, p) in pts.iter().enumerate() {
                if !(p[0].is_finite() && p[1].is_finite()) {
                    return Err(invalid(
                        &format!("{f}[{k}]"),
                        format!("[{}, {}]", p[0], p[1]),
                        "must be finite",
                    ));
                }
                if k > 0 && p[0] <= pts[k - 1][0] {
                    return Err(invalid(
                        &format!("{f}[{k}]"),
                        p[0],
                        format!(
                            "times must increase (the point before has t = {})",
                            pts[k - 1][0]
                        ),
                    ));
                }
            }
            let (t0, t1) = (pts[0][0], pts[pts.len() - 1][0]);
            if t0 > 0.0 || t1 < t_end {
                return Err(invalid(
                    &f,
                    format!("t from {t0} to {t1}"),
                    format!("must cover the run, from t ≤ 0 to t ≥ t_end = {t_end}"),
                ));
            }
        }
        Ok(())
    }
}

impl TankSpec {
    /// The tank of `[tank]` (after [`TankSpec::validate`]).
    pub fn build(&self) -> Result<Tank, CaseError> {
        let spec = self;
        let sig = |s: &Option<SignalSpec>, f: &str| s.as_ref().map(|s| s.build(f)).transpose();
        let drive = match &spec.rig {
            Some(r) => Drive::Rig(Rig {
                mass: r.mass,
                stiffness: r.stiffness,
                damping: r.damping,
                force: sig(&r.force, "tank.rig.force")?,
            }),
            None => Drive::Prescribed {
                surge: sig(&spec.surge, "tank.surge")?,
                heave: sig(&spec.heave, "tank.heave")?,
                roll: sig(&spec.roll, "tank.roll")?,
            },
        };
        Ok(Tank {
            pivot: spec.pivot,
            drive,
        })
    }

    /// Checks of `[tank]` that need the rest of the case (`periodic`: whether a side is
    /// periodic).
    pub fn validate(&self, t_end: f64, periodic: bool) -> Result<(), CaseError> {
        let spec = self;
        let p = spec.pivot;
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(invalid(
                "tank.pivot",
                format!("[{}, {}]", p[0], p[1]),
                "must be finite",
            ));
        }
        for (s, f) in [
            (&spec.surge, "tank.surge"),
            (&spec.heave, "tank.heave"),
            (&spec.roll, "tank.roll"),
        ] {
            if let Some(s) = s {
                s.validate(f, t_end)?;
            }
        }
        if spec.roll.is_some() && periodic {
            return Err(invalid(
                "tank.roll",
                "(given)",
                "a rolling tank must be closed: no side of [domain] may be periodic",
            ));
        }
        if let Some(r) = &spec.rig {
            if spec.surge.is_some() || spec.heave.is_some() || spec.roll.is_some() {
                return Err(invalid(
                    "tank.rig",
                    "(given)",
                    "a tank on a rig moves with it: give either [tank.rig] or surge/heave/roll",
                ));
            }
            let pos = |v: f64, f: &str| {
                if v.is_finite() && v > 0.0 {
                    Ok(())
                } else {
                    Err(invalid(f, v, "must be a positive number"))
                }
            };
            pos(r.mass, "tank.rig.mass")?;
            pos(r.stiffness, "tank.rig.stiffness")?;
            if !(r.damping.is_finite() && r.damping >= 0.0) {
                return Err(invalid("tank.rig.damping", r.damping, "must be ≥ 0"));
            }
            for (v, f) in [(r.x0, "tank.rig.x0"), (r.v0, "tank.rig.v0")] {
                if !v.is_finite() {
                    return Err(invalid(f, v, "must be finite"));
                }
            }
            if let Some(s) = &r.force {
                s.validate("tank.rig.force", t_end)?;
            }
        }
        Ok(())
    }
}
