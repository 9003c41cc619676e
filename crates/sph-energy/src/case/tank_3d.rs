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

use super::tank::SignalSpec;
use super::{CaseError, invalid};
use crate::motion::six_dof::{DOF, SixDof};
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

    /// The motion, every signal checked over [0, t_end] (errors name `tank.<dof>`).
    pub fn motion(&self, t_end: f64) -> Result<SixDof, CaseError> {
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
                "a [tank] needs at least one of surge, sway, heave, roll, pitch, yaw",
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
        Ok(SixDof {
            pivot: self.pivot,
            dof,
        })
    }
}
