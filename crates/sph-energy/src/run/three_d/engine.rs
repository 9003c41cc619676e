//! Where a 3D run's steps are taken: this process ([`Engine::Local`]), or the ranks of a domain
//! decomposition ([`Engine::Ranks`], [`crate::integrator::dist`]), rank 0 driving the run and
//! telling the others, which [`follow`] it, what comes next: a step, a gather of the whole
//! state for its rows and checkpoints, or the end. Every output is rank 0's, written as one
//! process writes it.

use super::super::RunError;
use super::Run3d;
use crate::case::three_d::Case3d;
use crate::comm::Comm;
use crate::integrator::dist::{DecompositionReport, Dist, Local};
use crate::integrator::nd::{self as ind, StagesNd};
use crate::integrator::{StepInfo, TimeStepControl};
use crate::neighbours::NeighbourError;
use crate::particles::State;
use crate::scheme::nd::{SchemeNd, WorkspaceNd};
use serde::{Deserialize, Serialize};

/// The time-step control of a run of `scheme` as `spec` says.
pub(super) fn control(scheme: &SchemeNd<3>, spec: &Run3d) -> TimeStepControl {
    let mut ctl = ind::control_of(scheme);
    ctl.courant_acoustic = spec.courant_acoustic;
    ctl
}

/// What rank 0 gives the others to start: the case run, how, and the state at the start (packed,
/// or read from a checkpoint), with the imbalance that cuts the slabs again.
#[derive(Serialize, Deserialize)]
struct Start {
    case_text: String,
    spec: Run3d,
    state: State<3>,
    threshold: f64,
    /// The steps taken before (a resumed run's).
    steps: u64,
}

/// Rank 0's word to the others between steps.
enum Word {
    Step(f64),
    Gather,
    Stop,
}

impl Word {
    fn bytes(&self) -> Vec<u8> {
        let (tag, x) = match self {
            Word::Step(dt) => (0u8, *dt),
            Word::Gather => (1, 0.0),
            Word::Stop => (2, 0.0),
        };
        let mut b = vec![tag];
        b.extend_from_slice(&x.to_le_bytes());
        b
    }
    fn read(b: &[u8]) -> Option<Word> {
        let x = f64::from_le_bytes(b.get(1..9)?.try_into().ok()?);
        match b.first()? {
            0 => Some(Word::Step(x)),
            1 => Some(Word::Gather),
            2 => Some(Word::Stop),
            _ => None,
        }
    }
}

/// Rank 0 could not start the run: the others are told so (an empty start) and stop.
pub fn abort_followers(comm: &dyn Comm) {
    comm.broadcast(Some(Vec::new()));
}

/// A 3D run's stepping.
pub(super) enum Engine<'c> {
    Local {
        ws: Box<WorkspaceNd<3>>,
        stages: Box<StagesNd<3>>,
    },
    Ranks {
        dist: Box<Dist<'c, 3>>,
        local: Box<Local<3>>,
        comm: &'c dyn Comm,
        /// The others wait for rank 0's word (false once a step failed on every rank).
        listening: bool,
    },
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
        (threshold, steps): (f64, u64),
    ) -> Result<Self, RunError> {
        let start = Start {
            case_text: case_text.to_string(),
            spec: *spec,
            state: state.clone(),
            threshold,
            steps,
        };
        let bytes = postcard::to_allocvec(&start).expect("a start serialises");
        comm.broadcast(Some(bytes));
        // every rank says whether it could set the run up (an empty word: it could)
        let said = comm.all_gather(Vec::new());
        if let Some((r, why)) = said.iter().enumerate().find(|(_, w)| !w.is_empty()) {
            return Err(RunError::Ranks(format!(
                "rank {r} could not set the run up: {}",
                String::from_utf8_lossy(why)
            )));
        }
        let (mut dist, local) = Dist::new(scheme.clone(), comm, state);
        dist.threshold = threshold;
        Ok(Engine::Ranks {
            dist: Box::new(dist),
            local: Box::new(local),
            comm,
            listening: true,
        })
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
            Engine::Ranks {
                dist,
                local,
                comm,
                listening,
            } => {
                comm.broadcast(Some(Word::Step(dt_max).bytes()));
                let r = dist.step(local, ctl, dt_max);
                match r {
                    Ok((info, bad)) => {
                        (state.t, state.acc, state.rig) =
                            (local.state.t, local.state.acc, local.state.rig);
                        if let Some((i, rho)) = bad {
                            state.rho[i] = rho;
                        }
                        Ok((info, bad.map(|b| b.0)))
                    }
                    Err(e) => {
                        *listening = false;
                        Err(e)
                    }
                }
            }
        }
    }

    /// The whole state's particles as the steps left them (on the ranks, gathered).
    pub(super) fn sync(&mut self, state: &mut State<3>) {
        if let Engine::Ranks {
            dist, local, comm, ..
        } = self
        {
            comm.broadcast(Some(Word::Gather.bytes()));
            dist.gather(local, Some(state));
        }
    }

    /// The others told the run is over (where they still listen).
    pub(super) fn stop(&mut self) {
        if let Engine::Ranks {
            comm, listening, ..
        } = self
            && *listening
        {
            comm.broadcast(Some(Word::Stop.bytes()));
            *listening = false;
        }
    }

    pub(super) fn report(&self) -> Option<DecompositionReport> {
        match self {
            Engine::Local { .. } => None,
            Engine::Ranks { dist, .. } => Some(dist.report.clone()),
        }
    }
}

/// A rank other than 0 of a 3D run over `comm`: the start from rank 0, then its steps and
/// gathers until its word to stop (or a step failing on every rank, whose error this returns).
pub fn follow(comm: &dyn Comm) -> Result<(), RunError> {
    let bytes = comm.broadcast(None);
    if bytes.is_empty() {
        return Err(RunError::Ranks(
            "rank 0 stopped before the run began (its error says why)".into(),
        ));
    }
    let set_up = postcard::from_bytes::<Start>(&bytes)
        .map_err(|e| RunError::Ranks(format!("rank 0's start does not read: {e}")))
        .and_then(|start| {
            let scheme = Case3d::from_toml(&start.case_text)?.build()?.scheme;
            Ok((start, scheme))
        });
    // rank 0 waits for every rank's word on its set-up
    let word = set_up
        .as_ref()
        .err()
        .map_or_else(Vec::new, |e| e.to_string().into_bytes());
    comm.all_gather(word);
    let (start, scheme) = set_up?;
    let ctl = control(&scheme, &start.spec);
    let (mut dist, mut local) = Dist::new(scheme, comm, &start.state);
    dist.threshold = start.threshold;
    let mut steps = start.steps;
    loop {
        match Word::read(&comm.broadcast(None)) {
            Some(Word::Step(dt_max)) => {
                steps += 1;
                let t = local.state.t;
                dist.step(&mut local, &ctl, dt_max)
                    .map_err(|source| RunError::Neighbours {
                        step: steps,
                        t,
                        source,
                    })?;
            }
            Some(Word::Gather) => dist.gather(&local, None),
            Some(Word::Stop) => return Ok(()),
            None => return Err(RunError::Ranks("rank 0 said something unreadable".into())),
        }
    }
}
