//! The `[tank]` table of a 3D case file: a prescribed rigid-body motion in six degrees of
//! freedom about `pivot` ([`crate::motion::six_dof`]): `surge`, `sway`, `heave` (the pivot's lab
//! x, y, z displacement) and `roll`, `pitch`, `yaw` (radians, right-handed about x, y, z, composed
//! yaw–pitch–roll), each a signal as in a 2D case (`amplitude`, `period`, `phase`, `ramp`, or
//! `series`).
//!
//! ```toml
//! [tank]
//! pivot = [0.4, 0.031, 0.0]
//! pitch = { amplitude = 0.07, period = 1.6, ramp = 1.6 }
//! ```

use super::tank::{RigSpec, RollRigSpec, SignalSpec, TankSpec};
use super::{CaseError, invalid};
use crate::motion::Tank;
use crate::motion::six_dof::{DOF, SixDof};
use crate::particles::RigState;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tank3dSpec {
    /// The pivot in tank coordinates (default the origin).
    #[serde(default)]
    pub pivot: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surge: Option<SignalSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sway: Option<SignalSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heave: Option<SignalSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roll: Option<SignalSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch: Option<SignalSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw: Option<SignalSpec>,
    /// The tank on a sway spring–mass along x (a 2D case's `[tank.rig]`), instead of a
    /// prescribed motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig: Option<RigSpec>,
    /// The tank on a rolling body about the pivot's y axis, roll positive from x towards z (a 2D
    /// case's `[tank.roll_rig]`, SPHERIC benchmark 9), instead of a prescribed motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roll_rig: Option<RollRigSpec>,
}

impl Tank3dSpec {
    fn signals(&self) -> [&Option<SignalSpec>; 6] {
        [
            &self.surge,
            &self.sway,
            &self.heave,
            &self.roll,
            &self.pitch,
            &self.yaw,
        ]
    }

    /// The tank on a rig in its x–z plane and the structure's state at t = 0 (`None` for a
    /// prescribed motion): the 2D tank of the same tables, checked as a 2D case checks them
    /// (`gravity` = |g|, `periodic`: whether a side of the domain is).
    pub fn planar(
        &self,
        t_end: f64,
        gravity: f64,
        periodic: bool,
    ) -> Result<Option<(Tank, RigState)>, CaseError> {
        if self.rig.is_none() && self.roll_rig.is_none() {
            return Ok(None);
        }
        if self.signals().iter().any(|s| s.is_some()) {
            return Err(invalid(
                if self.rig.is_some() {
                    "tank.rig"
                } else {
                    "tank.roll_rig"
                },
                "(given)",
                "a tank on a rig moves with it: give either a rig or the prescribed signals",
            ));
        }
        let spec = TankSpec {
            pivot: [self.pivot[0], self.pivot[2]],
            surge: None,
            heave: None,
            roll: None,
            rig: self.rig.clone(),
            roll_rig: self.roll_rig.clone(),
        };
        spec.validate(t_end, periodic)?;
        let tank = spec.build(gravity)?;
        let (x, v) = match (&self.rig, &self.roll_rig) {
            (Some(r), _) => (r.x0, r.v0),
            (None, Some(r)) => (r.theta0, r.omega0),
            (None, None) => unreachable!("checked above"),
        };
        Ok(Some((tank, RigState { x, v, a: 0.0 })))
    }

    /// The prescribed motion, every signal checked over [0, t_end] (errors name
    /// `tank.<dof>`); `None` for a tank on a rig ([`Tank3dSpec::planar`]).
    pub fn motion(&self, t_end: f64) -> Result<Option<SixDof>, CaseError> {
        if self.rig.is_some() || self.roll_rig.is_some() {
            return Ok(None);
        }
        if self.pivot.iter().any(|v| !v.is_finite()) {
            return Err(invalid(
                "tank.pivot",
                format!("{:?}", self.pivot),
                "must be finite",
            ));
        }
        let sigs = self.signals();
        if sigs.iter().all(|s| s.is_none()) {
            return Err(invalid(
                "tank",
                "{}",
                "a [tank] needs at least one of surge, sway, heave, roll, pitch, yaw, or a rig",
            ));
        }
        let mut dof: [Option<crate::motion::Signal>; 6] = Default::default();
        for (k, s) in sigs.iter().enumerate() {
            if let Some(s) = s {
                let field = format!("tank.{}", DOF[k]);
                s.validate(&field, t_end)?;
                dof[k] = Some(s.build(&field)?);
            }
        }
        Ok(Some(SixDof {
            pivot: self.pivot,
            dof,
        }))
    }
}
