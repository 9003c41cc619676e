//! A run over the ranks of a domain decomposition ([`crate::integrator::dist`]): rank 0 drives
//! the run and writes every file as one process does; the other ranks [`follow`] its word (a
//! step, a gather of the whole state for its rows and checkpoints, the end). The same for a 3D
//! case and for a 2D one in the plain form ([`SchemeNd::plain_of`]).

use super::RunError;
use super::three_d::Run3d;
use crate::case::Case;
use crate::case::three_d::Case3d;
use crate::comm::Comm;
use crate::integrator::dist::{DecompositionReport, Dist, Local};
use crate::integrator::{StepInfo, TimeStepControl};
use crate::neighbours::NeighbourError;
use crate::particles::State;
use crate::scheme::nd::SchemeNd;
use serde::{Deserialize, Serialize};

/// What rank 0 gives the others to start: the case (its dimension, its TOML, a 3D run's spec);
/// once every rank has set it up, each its part of the state at the start (packed, or read from
/// a checkpoint: [`Dist::scatter`]).
#[derive(Serialize, Deserialize)]
struct Start {
    dim: u8,
    case_text: String,
    spec: Option<Run3d>,
    /// The imbalance that cuts the slabs again, and the steps taken before (a resumed run's).
    threshold: f64,
    steps: u64,
}

/// Rank 0's word to the others between steps.
enum Word {
    Step(f64),
    /// A step, then the whole state gathered (a 2D run checks every particle at every step).
    StepGather(f64),
    Gather,
    Stop,
}

impl Word {
    fn bytes(&self) -> Vec<u8> {
        let (tag, x) = match self {
            Word::Step(dt) => (0u8, *dt),
            Word::StepGather(dt) => (1, *dt),
            Word::Gather => (2, 0.0),
            Word::Stop => (3, 0.0),
        };
        let mut b = vec![tag];
        b.extend_from_slice(&x.to_le_bytes());
        b
    }
    fn read(b: &[u8]) -> Option<Word> {
        let x = f64::from_le_bytes(b.get(1..9)?.try_into().ok()?);
        match b.first()? {
            0 => Some(Word::Step(x)),
            1 => Some(Word::StepGather(x)),
            2 => Some(Word::Gather),
            3 => Some(Word::Stop),
            _ => None,
        }
    }
}

/// Rank 0 could not start the run: the others are told so (an empty start) and stop.
pub fn abort_followers(comm: &dyn Comm) {
    comm.broadcast(Some(Vec::new()));
}

/// The case a run over ranks starts from, as rank 0 has it.
pub(crate) enum StartCase<'a> {
    TwoD(&'a Case),
    ThreeD(&'a str, &'a Run3d),
}

/// Rank 0's side of a run over ranks.
pub(crate) struct Ranks<'c, const D: usize> {
    dist: Box<Dist<'c, D>>,
    local: Box<Local<D>>,
    comm: &'c dyn Comm,
    /// The others wait for rank 0's word (false once a step failed on every rank).
    listening: bool,
}

impl<'c, const D: usize> Ranks<'c, D> {
    /// Start the other ranks of `comm` at `state` (the run of `case` with `scheme`).
    pub(crate) fn start(
        comm: &'c dyn Comm,
        scheme: &SchemeNd<D>,
        case: StartCase,
        state: &State<D>,
        (threshold, steps): (f64, u64),
    ) -> Result<Self, RunError>
    where
        State<D>: Serialize + serde::de::DeserializeOwned,
    {
        if crate::integrator::dist::slab_axis(&scheme.domain).is_none() {
            abort_followers(comm);
            return Err(RunError::Ranks(
                "every axis of the box is periodic: the slabs are cut along one that is not \
                 (run this case on one process, without mpirun)"
                    .into(),
            ));
        }
        let (case_text, spec) = match case {
            StartCase::TwoD(c) => (toml::to_string(c).expect("a case serialises"), None),
            StartCase::ThreeD(t, s) => (t.to_string(), Some(*s)),
        };
        let start = Start {
            dim: D as u8,
            case_text,
            spec,
            threshold,
            steps,
        };
        comm.broadcast(Some(
            postcard::to_allocvec(&start).expect("a start serialises"),
        ));
        // every rank says whether it could set the run up (an empty word: it could)
        let said = comm.all_gather(Vec::new());
        if let Some((r, why)) = said.iter().enumerate().find(|(_, w)| !w.is_empty()) {
            return Err(RunError::Ranks(format!(
                "rank {r} could not set the run up: {}",
                String::from_utf8_lossy(why)
            )));
        }
        let (mut dist, local) = Dist::scatter(scheme.clone(), comm, Some(state));
        dist.threshold = threshold;
        Ok(Ranks {
            dist: Box::new(dist),
            local: Box::new(local),
            comm,
            listening: true,
        })
    }

    /// One step over the ranks: `state`'s time, integrals and rig (its particles too with
    /// `gather`, else at the next [`Ranks::sync`]), and the first density that is not finite
    /// and positive (index in the whole).
    pub(crate) fn step(
        &mut self,
        state: &mut State<D>,
        ctl: &TimeStepControl,
        dt_max: f64,
        gather: bool,
    ) -> Result<(StepInfo, Option<usize>), NeighbourError> {
        let w = if gather {
            Word::StepGather(dt_max)
        } else {
            Word::Step(dt_max)
        };
        self.comm.broadcast(Some(w.bytes()));
        match self.dist.step(&mut self.local, ctl, dt_max) {
            Ok((info, bad)) => {
                let l = &self.local.state;
                (state.t, state.acc, state.rig) = (l.t, l.acc, l.rig);
                if gather {
                    self.dist.gather(&self.local, Some(state));
                }
                if let Some((i, rho)) = bad {
                    state.rho[i] = rho;
                }
                Ok((info, bad.map(|b| b.0)))
            }
            Err(e) => {
                self.listening = false;
                Err(e)
            }
        }
    }

    /// The whole state's particles as the steps left them, gathered from the ranks.
    pub(crate) fn sync(&mut self, state: &mut State<D>) {
        self.comm.broadcast(Some(Word::Gather.bytes()));
        self.dist.gather(&self.local, Some(state));
    }

    /// The others told the run is over (where they still listen).
    pub(crate) fn stop(&mut self) {
        if self.listening {
            self.comm.broadcast(Some(Word::Stop.bytes()));
            self.listening = false;
        }
    }

    pub(crate) fn report(&self) -> DecompositionReport {
        self.dist.report.clone()
    }
}

/// The scheme and time-step control a follower rebuilds from the start's case.
fn set_up_2d(start: &Start) -> Result<(SchemeNd<2>, TimeStepControl), RunError> {
    // the scheme alone: the particles come from rank 0
    let (scheme, control) = Case::from_toml(&start.case_text)?.scheme()?;
    let nd = SchemeNd::plain_of(&scheme).map_err(RunError::Ranks)?;
    Ok((nd, control))
}

fn set_up_3d(start: &Start) -> Result<(SchemeNd<3>, TimeStepControl), RunError> {
    // the scheme alone: the particles come from rank 0
    let (scheme, _) = Case3d::from_toml(&start.case_text)?.scheme()?;
    let spec = start
        .spec
        .ok_or_else(|| RunError::Ranks("a 3D start without its run".into()))?;
    let ctl = super::three_d::control(&scheme, &spec);
    Ok((scheme, ctl))
}

/// A rank other than 0 of a run over `comm`: the start from rank 0, then its steps and gathers
/// until its word to stop (or a step failing on every rank, whose error this returns).
pub fn follow(comm: &dyn Comm) -> Result<(), RunError> {
    let bytes = comm.broadcast(None);
    if bytes.is_empty() {
        return Err(RunError::Ranks(
            "rank 0 stopped before the run began (its error says why)".into(),
        ));
    }
    let start = postcard::from_bytes::<Start>(&bytes)
        .map_err(|e| RunError::Ranks(format!("rank 0's start does not read: {e}")));
    match start.as_ref().map(|s| s.dim) {
        Ok(2) => {
            let start = start?;
            let set = set_up_2d(&start);
            follow_set_up(comm, start, set)
        }
        Ok(_) => {
            let start = start?;
            let set = set_up_3d(&start);
            follow_set_up(comm, start, set)
        }
        Err(_) => {
            let e = start.err().expect("an error");
            comm.all_gather(e.to_string().into_bytes());
            Err(e)
        }
    }
}

/// A follower's run once it has tried to set it up (`set`), which every rank is told.
fn follow_set_up<const D: usize>(
    comm: &dyn Comm,
    start: Start,
    set: Result<(SchemeNd<D>, TimeStepControl), RunError>,
) -> Result<(), RunError>
where
    State<D>: Serialize + serde::de::DeserializeOwned,
{
    // rank 0 waits for every rank's word on its set-up
    let word = set
        .as_ref()
        .err()
        .map_or_else(Vec::new, |e| e.to_string().into_bytes());
    comm.all_gather(word);
    let (scheme, ctl) = set?;
    let (threshold, mut steps) = (start.threshold, start.steps);
    // a follower holds its own particles and halo only, sent by rank 0
    let (mut dist, mut local) = Dist::scatter(scheme, comm, None);
    dist.threshold = threshold;
    loop {
        let word = Word::read(&comm.broadcast(None));
        let (dt_max, gather) = match word {
            Some(Word::Step(dt)) => (dt, false),
            Some(Word::StepGather(dt)) => (dt, true),
            Some(Word::Gather) => {
                dist.gather(&local, None);
                continue;
            }
            Some(Word::Stop) => return Ok(()),
            None => return Err(RunError::Ranks("rank 0 said something unreadable".into())),
        };
        steps += 1;
        let t = local.state.t;
        dist.step(&mut local, &ctl, dt_max)
            .map_err(|source| RunError::Neighbours {
                step: steps,
                t,
                source,
            })?;
        if gather {
            dist.gather(&local, None);
        }
    }
}
