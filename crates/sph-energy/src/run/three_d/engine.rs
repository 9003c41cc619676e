//! Where a 3D run's steps are taken: this process ([`Engine::Local`]), or the ranks of a domain
//! decomposition ([`Engine::Ranks`], [`crate::run::ranks`]), rank 0 driving the run and writing
//! every output as one process writes it.

use super::super::RunError;
use super::super::ranks::{Ranks, StartCase};
use super::Run3d;
use crate::comm::Comm;
use crate::integrator::dist::DecompositionReport;
use crate::integrator::nd::{self as ind, StagesNd};
use crate::integrator::{StepInfo, TimeStepControl};
use crate::neighbours::NeighbourError;
use crate::particles::State;
use crate::scheme::nd::{SchemeNd, WorkspaceNd};

/// The time-step control of a run of `scheme` as `spec` says.
pub(crate) fn control(scheme: &SchemeNd<3>, spec: &Run3d) -> TimeStepControl {
    let mut ctl = ind::control_of(scheme);
    ctl.courant_acoustic = spec.courant_acoustic;
    ctl
}

/// A 3D run's stepping.
pub(super) enum Engine<'c> {
    Local {
        ws: Box<WorkspaceNd<3>>,
        stages: Box<StagesNd<3>>,
    },
    Ranks(Box<Ranks<'c, 3>>),
}

impl<'c> Engine<'c> {
    pub(super) fn local() -> Self {
        Engine::Local {
            ws: Box::default(),
            stages: Box::default(),
        }
    }

    /// Rank 0 of `comm` starting the others at `state` (the case `case_text` run as `spec`).
    pub(super) fn ranks(
        comm: &'c dyn Comm,
        scheme: &SchemeNd<3>,
        case_text: &str,
        spec: &Run3d,
        state: &State<3>,
        books: (f64, u64),
    ) -> Result<Self, RunError> {
        let case = StartCase::ThreeD(case_text, spec);
        Ok(Engine::Ranks(Box::new(Ranks::start(
            comm, scheme, case, state, books,
        )?)))
    }

    /// One step of `state` (on the ranks, its time, integrals and rig; the particles at the
    /// next [`Engine::sync`]), and the first density that is not finite and positive (index).
    pub(super) fn step(
        &mut self,
        scheme: &SchemeNd<3>,
        state: &mut State<3>,
        ctl: &TimeStepControl,
        dt_max: f64,
    ) -> Result<(StepInfo, Option<usize>), NeighbourError> {
        match self {
            Engine::Local { ws, stages } => {
                let info = ind::step(scheme, ws, stages, state, ctl, dt_max)?;
                let bad =
                    (0..state.len()).find(|&i| !state.rho[i].is_finite() || state.rho[i] <= 0.0);
                Ok((info, bad))
            }
            Engine::Ranks(r) => r.step(state, ctl, dt_max, false),
        }
    }

    /// The whole state's particles as the steps left them (on the ranks, gathered).
    pub(super) fn sync(&mut self, state: &mut State<3>) {
        if let Engine::Ranks(r) = self {
            r.sync(state);
        }
    }

    /// The others told the run is over (where they still listen).
    pub(super) fn stop(&mut self) {
        if let Engine::Ranks(r) = self {
            r.stop();
        }
    }

    pub(super) fn report(&self) -> Option<DecompositionReport> {
        match self {
            Engine::Local { .. } => None,
            Engine::Ranks(r) => Some(r.report()),
        }
    }
}
