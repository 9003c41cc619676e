//! The domain decomposition of the n-dimensional scheme: a [`Backend`] whose particles are split
//! between ranks in slabs along x (along the first axis that is not periodic), each rank advancing its own with a halo of the others'
//! (docs/architecture.md, "the decomposition"). It gives the bits of one process on any number
//! of ranks:
//!
//! * a rank holds, besides its own particles, every particle within two supports of them (the
//!   walls' extrapolation and δ-SPH's gradient of a neighbour reach one support beyond it),
//!   exchanged at every stage of RK4, all in the order of their indices in the whole;
//! * its cell grids are anchored at the whole's lower corner ([`crate::scheme::nd::Part`]), so
//!   every particle's neighbours come in the order one process gives them;
//! * the powers are summed exactly and rounded once ([`crate::exact`]), the maxima are exact;
//! * the element-wise stage updates are those of [`super::nd::CpuNd`], in the same order.
//!
//! Between steps, particles that crossed into another slab move there; when the ranks' counts
//! drift apart past a threshold, the slabs are cut again from the particles' histogram along their axis.

use super::nd::rule_of;
use super::{StepInfo, TimeStepControl, step_on};
use crate::comm::{Comm, Reader, Timed, put_f64s};
use crate::neighbours::NeighbourError;
use crate::particles::{State, Vector};
use crate::scheme::nd::{SchemeNd, WorkspaceNd};
use serde::{Deserialize, Serialize};

mod slabs;
mod stage;
mod stepping;

pub use slabs::Slabs;
pub use slabs::slab_axis;
use slabs::{cut_of, cut_whole};
use stepping::Stepping;

/// Layers of the slabs' grid per kernel support: the slabs are cut between whole layers, so
/// finer layers balance many ranks better (16 slabs over a short column).
pub const LAYERS_PER_SUPPORT: usize = 12;

/// Layers a halo reaches beyond a slab: two supports, and two thirds of one for the floor of a
/// layer's index and a step's motion (a particle moves less than 0.2 h in a step of the
/// acoustic limit).
pub const HALO_LAYERS: usize = 2 * LAYERS_PER_SUPPORT + 2 * LAYERS_PER_SUPPORT / 3;

/// Re-partition when the largest rank's particles exceed the mean by this fraction.
pub const DEFAULT_IMBALANCE: f64 = 0.1;

/// A rank's particles: its part of the whole state, in increasing index of the whole.
#[derive(Debug, Clone, PartialEq)]
pub struct Local<const D: usize> {
    pub state: State<D>,
    /// Each particle's index in the whole state.
    pub index: Vec<usize>,
}

impl<const D: usize> Local<D> {
    /// The particles of `whole` at `index` (increasing), with its time, integrals and rig.
    pub fn select(whole: &State<D>, index: Vec<usize>) -> Local<D> {
        let state = State {
            pos: index.iter().map(|&i| whole.pos[i]).collect(),
            vel: index.iter().map(|&i| whole.vel[i]).collect(),
            rho: index.iter().map(|&i| whole.rho[i]).collect(),
            e: index.iter().map(|&i| whole.e[i]).collect(),
            mass: index.iter().map(|&i| whole.mass[i]).collect(),
            id: index.iter().map(|&i| whole.id[i]).collect(),
            t: whole.t,
            acc: whole.acc,
            rig: whole.rig,
        };
        Local { state, index }
    }
}

/// How the decomposition went (summary.json).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct DecompositionReport {
    pub ranks: usize,
    /// Cuts of the slabs after the first.
    pub repartitions: u64,
    /// max/mean − 1 of the ranks' particles: the largest seen at a step and the mean over steps.
    pub max_imbalance: f64,
    pub mean_imbalance: f64,
    /// Halo particles held by this rank at the last step (rank 0's), and its own.
    pub halo_particles: usize,
    pub own_particles: usize,
    /// Seconds rank 0 spent in collective calls (halo exchange, reductions, migration, gathers),
    /// and their share of its stepping time.
    pub comm_seconds: f64,
    pub comm_share: f64,
    #[serde(skip)]
    pub steps: u64,
    #[serde(skip)]
    pub step_seconds: f64,
}

/// A halo particle's index in the whole, position, velocity, density and mass.
type HaloParticle<const D: usize> = (usize, Vector<D>, Vector<D>, f64, f64);

/// Where a local particle's data comes from: this rank's particle `i`, or a halo message.
#[derive(Debug, Clone, Copy)]
enum Source {
    Own(usize),
    Halo(usize, usize),
}

/// The decomposition's backend state on one rank (see the module's doc).
pub struct Dist<'c, const D: usize> {
    /// The scheme with this rank's share of the wall particles ([`Dist::share_walls`]).
    pub scheme: SchemeNd<D>,
    /// Every wall particle.
    all_walls: Option<std::sync::Arc<crate::boundary::walls_nd::WallsNd<D>>>,
    comm: Timed<'c>,
    /// The axis the slabs are cut along ([`slab_axis`]).
    pub axis: usize,
    pub slabs: Slabs,
    /// Re-partition past this imbalance (max/mean − 1).
    pub threshold: f64,
    /// The imbalance just after the last cut (whole layers may allow no better): a cut again
    /// waits until the imbalance has grown half a threshold past it.
    floor: f64,
    ws: WorkspaceNd<D>,
    /// This step's halo: the own particles sent to each rank.
    send: Vec<Vec<usize>>,
    /// The local particles (own and halo) in order of their index in the whole.
    merged: Vec<Source>,
    /// The local slot of each own particle.
    own_slot: Vec<usize>,
    mask: Vec<bool>,
    /// Received halo values per rank: index, position, velocity, density, mass.
    halo: Vec<Vec<HaloParticle<D>>>,
    lpos: Vec<Vector<D>>,
    lvel: Vec<Vector<D>>,
    lrho: Vec<f64>,
    lmass: Vec<f64>,
    // RK4's stage particles and sums of the own particles (as `super::nd::StagesNd`)
    stages: super::nd::StagesNd<D>,
    pub report: DecompositionReport,
}

impl<'c, const D: usize> Dist<'c, D> {
    /// The backend of `scheme` on this rank of `comm`, and this rank's particles of `whole`
    /// (every rank given the same whole state).
    pub fn new(scheme: SchemeNd<D>, comm: &'c dyn Comm, whole: &State<D>) -> (Self, Local<D>) {
        let (axis, width) = cut_of(&scheme);
        // every rank holds the whole: the cut needs no message
        let (slabs, mut owned) = cut_whole(axis, width, comm.size(), whole);
        let local = Local::select(whole, std::mem::take(&mut owned[comm.rank()]));
        Self::assemble(scheme, comm, axis, slabs, local)
    }

    /// [`Dist::new`] with the whole state on rank 0 alone (`None` on the others): rank 0 cuts
    /// the slabs and sends each rank its particles, so that no other rank holds the whole.
    pub fn scatter(
        scheme: SchemeNd<D>,
        comm: &'c dyn Comm,
        whole: Option<&State<D>>,
    ) -> (Self, Local<D>)
    where
        State<D>: Serialize + serde::de::DeserializeOwned,
    {
        let (axis, width) = cut_of(&scheme);
        let mut send = vec![Vec::new(); comm.size()];
        let mut mine = None;
        if let Some(w) = whole {
            let (slabs, owned) = cut_whole(axis, width, comm.size(), w);
            for (r, index) in owned.into_iter().enumerate() {
                let part = Local::select(w, index);
                if r == comm.rank() {
                    mine = Some((slabs.clone(), part));
                } else {
                    send[r] = postcard::to_allocvec(&(&slabs, &part.index, &part.state))
                        .expect("a part serialises");
                }
            }
        }
        let got = comm.all_to_all(send);
        let (slabs, local) = mine.unwrap_or_else(|| {
            let (slabs, index, state): (Slabs, Vec<usize>, State<D>) =
                postcard::from_bytes(&got[0]).expect("rank 0's part reads");
            (slabs, Local { state, index })
        });
        Self::assemble(scheme, comm, axis, slabs, local)
    }

    /// The backend on this rank with its slabs and particles.
    fn assemble(
        scheme: SchemeNd<D>,
        comm: &'c dyn Comm,
        axis: usize,
        slabs: Slabs,
        local: Local<D>,
    ) -> (Self, Local<D>) {
        let all_walls = scheme.walls.clone();
        let mut d = Dist {
            all_walls,
            scheme,
            comm: Timed { comm, seconds: 0.0 },
            axis,
            slabs,
            threshold: DEFAULT_IMBALANCE,
            floor: 0.0,
            ws: WorkspaceNd::default(),
            send: Vec::new(),
            merged: Vec::new(),
            own_slot: Vec::new(),
            mask: Vec::new(),
            halo: Vec::new(),
            lpos: Vec::new(),
            lvel: Vec::new(),
            lrho: Vec::new(),
            lmass: Vec::new(),
            stages: Default::default(),
            report: DecompositionReport {
                ranks: comm.size(),
                ..Default::default()
            },
        };
        d.share_walls();
        (d, local)
    }

    /// This rank's wall particles: those within two supports of its slab (a wall particle in
    /// reach of an own particle, wherever a step takes it, is among them; their order is the
    /// whole's, so the ghosts' order is too).
    fn share_walls(&mut self) {
        let Some(all) = &self.all_walls else { return };
        let (me, s) = (self.comm.comm.rank(), &self.slabs);
        let margin = 2.0 * self.scheme.kernel.support();
        let lo = match s.first[me] {
            0 => f64::NEG_INFINITY,
            f => s.x0 + f as f64 * s.width - margin,
        };
        let hi = match s.first[me + 1] {
            usize::MAX => f64::INFINITY,
            f => s.x0 + f as f64 * s.width + margin,
        };
        self.scheme.walls = Some(std::sync::Arc::new(all.within(self.axis, lo, hi)));
    }

    /// The communication time so far (seconds).
    pub fn comm_seconds(&self) -> f64 {
        self.comm.seconds
    }

    /// One RK4 step of the whole (this rank's `local` part): particles moved to their slabs
    /// first (and the slabs cut again past the threshold), then [`step_on`] over the ranks.
    /// Also the first density that is not finite and positive, by index in the whole, the same
    /// on every rank.
    pub fn step(
        &mut self,
        local: &mut Local<D>,
        ctl: &TimeStepControl,
        dt_max: f64,
    ) -> Result<(StepInfo, Option<(usize, f64)>), NeighbourError> {
        let started = std::time::Instant::now();
        self.migrate(local);
        let mut imbalance = self.imbalance(local.state.len());
        if imbalance > self.threshold && imbalance > self.floor + 0.5 * self.threshold {
            let xs: Vec<f64> = local.state.pos.iter().map(|p| p[self.axis]).collect();
            self.slabs = Slabs::cut(&mut self.comm, &xs, self.slabs.width);
            self.report.repartitions += 1;
            self.share_walls();
            self.migrate(local);
            imbalance = self.imbalance(local.state.len());
            self.floor = imbalance;
        }
        let rule = rule_of(&self.scheme);
        let info = {
            let mut b = Stepping {
                dist: self,
                index: &local.index,
            };
            step_on(&mut b, &rule, &mut local.state, ctl, dt_max)?
        };
        let s = &local.state;
        let bad = (0..s.len())
            .find(|&i| !s.rho[i].is_finite() || s.rho[i] <= 0.0)
            .map_or([f64::INFINITY, 0.0], |i| [local.index[i] as f64, s.rho[i]]);
        let mut b = Vec::new();
        put_f64s(&mut b, bad);
        let bad = self
            .comm
            .all_gather(b)
            .iter()
            .map(|g| {
                let mut r = Reader::new(g);
                (r.f64(), r.f64())
            })
            .fold((f64::INFINITY, 0.0), |m, x| if x.0 < m.0 { x } else { m });
        let r = &mut self.report;
        r.steps += 1;
        r.max_imbalance = r.max_imbalance.max(imbalance);
        r.mean_imbalance += (imbalance - r.mean_imbalance) / r.steps as f64;
        r.own_particles = local.state.len();
        r.halo_particles = self.merged.len() - local.state.len();
        r.step_seconds += started.elapsed().as_secs_f64();
        r.comm_seconds = self.comm.seconds;
        r.comm_share = r.comm_seconds / r.step_seconds.max(1e-300);
        Ok((info, bad.0.is_finite().then_some((bad.0 as usize, bad.1))))
    }

    /// max/mean − 1 of the ranks' particle counts (`mine` this rank's).
    fn imbalance(&mut self, mine: usize) -> f64 {
        let counts: Vec<f64> = self
            .comm
            .all_gather((mine as u64).to_le_bytes().to_vec())
            .iter()
            .map(|b| Reader::new(b).u64() as f64)
            .collect();
        let mean = counts.iter().sum::<f64>() / counts.len() as f64;
        let max = counts.iter().fold(0.0f64, |m, &c| m.max(c));
        if mean > 0.0 { max / mean - 1.0 } else { 0.0 }
    }

    /// Move the particles that left this rank's slab to their owners.
    fn migrate(&mut self, local: &mut Local<D>) {
        let (me, size) = (self.comm.comm.rank(), self.comm.comm.size());
        let s = &local.state;
        let mut send = vec![Vec::new(); size];
        let mut keep = Vec::with_capacity(s.len());
        for i in 0..s.len() {
            let o = self.slabs.owner(s.pos[i][self.axis]);
            if o == me {
                keep.push(i);
                continue;
            }
            let b = &mut send[o];
            b.extend_from_slice(&(local.index[i] as u64).to_le_bytes());
            b.extend_from_slice(&s.id[i].to_le_bytes());
            put_f64s(b, s.pos[i].iter().chain(&s.vel[i]).copied());
            put_f64s(b, [s.rho[i], s.e[i], s.mass[i]]);
        }
        if size == 1 {
            return;
        }
        let got = self.comm.all_to_all(send);
        if keep.len() == s.len() && got.iter().all(|g| g.is_empty()) {
            return;
        }
        // (index in the whole, id, pos, vel, rho, e, mass) of the kept and the arrived
        let mut all: Vec<(usize, u64, Vector<D>, Vector<D>, [f64; 3])> = keep
            .iter()
            .map(|&i| {
                (
                    local.index[i],
                    s.id[i],
                    s.pos[i],
                    s.vel[i],
                    [s.rho[i], s.e[i], s.mass[i]],
                )
            })
            .collect();
        for g in &got {
            let mut r = Reader::new(g);
            while !r.is_empty() {
                let gi = r.u64() as usize;
                let id = r.u64();
                let p = std::array::from_fn(|_| r.f64());
                let v = std::array::from_fn(|_| r.f64());
                let q = [r.f64(), r.f64(), r.f64()];
                all.push((gi, id, p, v, q));
            }
        }
        all.sort_unstable_by_key(|x| x.0);
        let st = &mut local.state;
        local.index = all.iter().map(|x| x.0).collect();
        st.id = all.iter().map(|x| x.1).collect();
        st.pos = all.iter().map(|x| x.2).collect();
        st.vel = all.iter().map(|x| x.3).collect();
        st.rho = all.iter().map(|x| x.4[0]).collect();
        st.e = all.iter().map(|x| x.4[1]).collect();
        st.mass = all.iter().map(|x| x.4[2]).collect();
    }

    /// The whole state on rank 0 (`whole` there; its masses and ids are the run's): every
    /// rank's particles, with the time, integrals and rig of this step.
    pub fn gather(&mut self, local: &Local<D>, whole: Option<&mut State<D>>) {
        let size = self.comm.comm.size();
        let s = &local.state;
        let mut b = Vec::with_capacity(s.len() * (2 + 2 * D) * 8);
        for i in 0..s.len() {
            b.extend_from_slice(&(local.index[i] as u64).to_le_bytes());
            put_f64s(&mut b, s.pos[i].iter().chain(&s.vel[i]).copied());
            put_f64s(&mut b, [s.rho[i], s.e[i]]);
        }
        let mut send = vec![Vec::new(); size];
        send[0] = b;
        let got = self.comm.all_to_all(send);
        if let Some(w) = whole {
            for g in &got {
                let mut r = Reader::new(g);
                while !r.is_empty() {
                    let i = r.u64() as usize;
                    w.pos[i] = std::array::from_fn(|_| r.f64());
                    w.vel[i] = std::array::from_fn(|_| r.f64());
                    w.rho[i] = r.f64();
                    w.e[i] = r.f64();
                }
            }
            (w.t, w.acc, w.rig) = (s.t, s.acc, s.rig);
        }
    }
}
