//! Right-hand side of the WCSPH scheme (paper eq. IV.24–IV.25, corrected as in docs/theory.md
//! §0) and its exact power bookkeeping (docs/theory.md §3.2, §5).
//!
//! The scheme knows nothing of output: it maps a state to rates and powers. One evaluation runs
//! four passes:
//! 1. the fluid cell list and, beside it, the wall model's ghosts and their cell list;
//! 2. [`workspace`]: the point data gathered in cell order;
//! 3. [`fluid_pairs`]: the fluid-fluid pairs, each once for both particles (vectorised);
//! 4. [`rates`]: the ghost pairs and every particle's rates and powers.
//!
//! The equations of one pair are written once, in [`equations`].

mod body;
mod delta;
pub mod equations;
pub mod faces;
mod fluid_pairs;
mod ghost_pairs;
mod les;
pub mod nd;
mod rates;
mod workspace;

pub use equations::K_VISC;
pub use les::{Les, strain_norm};
pub use workspace::{PassTimes, Workspace};

use crate::boundary::WallModel;
use crate::boundary::dummy::Contact;
use crate::boundary::dummy_lanes::FluidColumns;
use crate::boundary::mirror::build_ghosts;
use crate::boundary::{GhostParams, Ghosts};
use crate::domain::Domain;
use crate::domain::geometry::Occluders;
use crate::kernel::WendlandC2;
use crate::lanes::SimdForm;
use crate::ledger::Budget;
use crate::motion::{ApparentGravity, Frame};
use crate::neighbours::CellList;
use crate::neighbours::NeighbourError;
use crate::parallel::SetOnDrop;
use crate::particles::RigState;
use crate::particles::{DIM, Vec2, Vector};
use std::sync::atomic::{AtomicBool, Ordering};

pub(crate) use fluid_pairs::LANES;

/// Physical constants of the scheme, in `D` dimensions (the solver's 2 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Physics<const D: usize = DIM> {
    pub rho0: f64,
    pub c0: f64,
    /// Dynamic viscosity μ = ρ0 ν.
    pub mu: f64,
    pub gravity: Vector<D>,
}

impl<const D: usize> Physics<D> {
    /// The constants of a fluid of kinematic viscosity ν (the scheme uses μ = ρ0 ν, eq. IV.24).
    pub fn new(rho0: f64, c0: f64, nu: f64, gravity: Vector<D>) -> Self {
        Self {
            rho0,
            c0,
            mu: rho0 * nu,
            gravity,
        }
    }

    /// The kinematic viscosity ν = μ/ρ0 (the time step's viscous limit, docs/theory.md §4.3).
    #[inline]
    pub fn nu(&self) -> f64 {
        self.mu / self.rho0
    }

    /// Linear state equation p = c0² (ρ - ρ0)   (paper eq. II.2).
    #[inline]
    pub fn pressure(&self, rho: f64) -> f64 {
        equations::pressure(self.c0, self.rho0, rho)
    }
}

/// Rates of one fluid particle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ParticleRates {
    /// Dρ/Dt (fluid and ghost neighbours).
    pub drho: f64,
    /// Du/Dt including gravity.
    pub acc: Vec2,
    /// De/Dt.
    pub de: f64,
    /// m (p/ρ²) Dρ/Dt: contribution to P_C (eq. IV.28).
    pub p_c: f64,
    /// Contribution to the fluid-fluid P_{D+B} (docs/theory.md §0.2), ≤ 0.
    pub p_db_fluid: f64,
    /// m u·a^{visc,ghost}: viscous power at the walls, ≤ 0 (P_visc,wall, docs/theory.md §3.2).
    pub p_visc_wall: f64,
    /// m [u·a^{p,ghost} + (p/ρ²)(Dρ/Dt)^{ghost}]: ghost pressure power (P_wall,p, §3.2).
    pub p_wall_p: f64,
    /// m (p/ρ²) D^δ: the δ-SPH power (P_δ, docs/theory.md §0.4), 0 without it.
    pub p_delta: f64,
    /// m u·a^SGS: the eddy viscosity's power (P_SGS ≤ 0, docs/theory.md §0.5), 0 without it.
    pub p_sgs: f64,
    /// m u·a^faces: the front and back faces' friction power (P_faces ≤ 0, docs/theory.md
    /// §3.6), 0 without it.
    pub p_faces: f64,
}

/// Summed powers of one right-hand-side evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Powers {
    /// The powers of the ledger's terms ([`crate::ledger`]): P_{D+B} (wall viscous part
    /// included, ≤ 0), P_visc,wall, P_wall,p, P_C (eq. IV.28), P_δ, and for a moving tank P_ext
    /// (eq. 10.2, by `body::pass`), P_tank (eq. 10.4) and P_rig (eq. 10.7, both set by
    /// [`crate::integrator::evaluate`]).
    pub budget: Budget,
    /// Power of gravity Σ m g·u = -dE_P/dt.
    pub p_gravity: f64,
    /// Σ m u·a (= dE_K/dt).
    pub dek_dt: f64,
    /// Σ m ė (= dE_I/dt).
    pub dei_dt: f64,
    /// max |u| over fluid particles.
    pub max_speed: f64,
    /// max |a| over fluid particles.
    pub max_acc: f64,
    /// The largest rate v_n/d at which a fluid particle closes on a wall surface (dummy walls
    /// only, 0 otherwise; see [`crate::boundary::dummy::Contact::approach_rate`]).
    pub max_approach: f64,
    /// Number of ordered (fluid, neighbour) pairs inside the support, neighbour ≠ self.
    pub pairs: u64,
    /// Σ m (a − g − b): the walls' force on the fluid, tank axes (the fluid-fluid forces cancel
    /// pair by pair), eq. (10.3).
    pub wall_force: Vec2,
    /// Σ m r × (a − g − b): its moment about the origin.
    pub wall_moment: f64,
}

impl Powers {
    /// Sums of the powers and counts, maxima of the speeds.
    #[inline(always)]
    fn add(mut self, o: &Powers) -> Powers {
        self.budget.add(&o.budget);
        self.p_gravity += o.p_gravity;
        self.dek_dt += o.dek_dt;
        self.dei_dt += o.dei_dt;
        self.max_speed = self.max_speed.max(o.max_speed);
        self.max_acc = self.max_acc.max(o.max_acc);
        self.max_approach = self.max_approach.max(o.max_approach);
        self.pairs += o.pairs;
        self.wall_force[0] += o.wall_force[0];
        self.wall_force[1] += o.wall_force[1];
        self.wall_moment += o.wall_moment;
        self
    }
}

/// How the per-particle powers are summed into the totals of [`Powers`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reduction {
    /// Over fixed chunks of the cell order, each summed in order, then the chunks' sums in order:
    /// bitwise the same for any thread count (the default).
    #[default]
    Ordered,
    /// A parallel tree reduction (rayon fold/reduce): the grouping of the sums depends on the
    /// thread count and on work stealing, so totals may differ in the last bits between runs.
    /// Kept to measure what determinism costs (`sph-energy bench --determinism`).
    Unordered,
}

/// The scheme: kernel, physics and boundaries, and how the passes run (instruction set, the
/// reduction of the powers).
#[derive(Debug, Clone)]
pub struct Scheme {
    pub kernel: WendlandC2,
    pub physics: Physics,
    pub domain: Domain,
    pub reduction: Reduction,
    /// The instruction-set form of the vectorised passes (both give bitwise the same results).
    pub simd: SimdForm,
    /// The δ-SPH coefficient δ (docs/theory.md §0.4); 0: no density diffusion (the paper's).
    pub delta: f64,
    /// The δ-LES-SPH closure (docs/theory.md §0.5): an eddy viscosity and a density diffusion
    /// from the strain rate, in place of `delta`; `None`: no closure (the paper's).
    pub les: Option<Les>,
    /// The friction coefficient λ (1/s) of the tank's front and back faces on the 2D flow,
    /// a^faces = −λ u (docs/theory.md §3.6, [`faces::drag`]); `None`: no faces (a 2D tank).
    pub faces: Option<f64>,
    /// A moving tank (docs/theory.md §10): its body force is added by the integrator stage by
    /// stage through [`Scheme::apply_frame`]; `None` for a fixed box.
    pub tank: Option<crate::motion::Tank>,
    walls: WallModel,
    /// The dummy model's contact repulsion (docs/theory.md §3.3).
    contact: Option<Contact>,
    /// The thin plates, which cut the fluid pairs across them (docs/theory.md §3.4).
    occluders: Option<Occluders>,
}

impl Scheme {
    /// The scheme with the mirrored ghosts of the box's walls (the paper's).
    pub fn new(kernel: WendlandC2, physics: Physics, domain: Domain) -> Self {
        let walls = WallModel::Mirror(domain.walls());
        Self::with_walls(kernel, physics, domain, walls)
    }

    /// The scheme with the given wall model.
    pub fn with_walls(
        kernel: WendlandC2,
        physics: Physics,
        domain: Domain,
        walls: WallModel,
    ) -> Self {
        let contact = match &walls {
            WallModel::Dummy(dw) => Some(Contact::new(&domain, dw, physics.c0)),
            WallModel::Mirror(_) => None,
        };
        let occluders = match &walls {
            WallModel::Dummy(dw) if !dw.plates.is_empty() => Some(dw.occluders.clone()),
            _ => None,
        };
        Self {
            kernel,
            physics,
            domain,
            reduction: Reduction::Ordered,
            simd: SimdForm::Auto,
            delta: 0.0,
            les: None,
            faces: None,
            tank: None,
            walls,
            contact,
            occluders,
        }
    }

    /// The plates as the neighbour searches see them, if there are any.
    pub fn occluders(&self) -> Option<&Occluders> {
        self.occluders.as_ref()
    }

    /// Add the moving tank's body force of `frame` to the rates of the last evaluation
    /// (eq. 10.1), its power into `pw.budget.ext` and `pw.dek_dt`, and take the accelerations'
    /// maximum again.
    pub fn apply_frame(&self, ws: &mut Workspace, frame: &Frame, pw: &mut Powers) {
        let mut laps = workspace::Laps::start(ws);
        body::pass(ws, frame, pw);
        laps.lap(ws, |p| &mut p.frame);
    }

    /// The wall model.
    pub fn walls(&self) -> &WallModel {
        &self.walls
    }

    fn ghost_params(&self, frame: Option<Frame>) -> GhostParams {
        let ph = self.physics;
        GhostParams {
            support: self.kernel.support(),
            rho0: ph.rho0,
            c0: ph.c0,
            gravity: ApparentGravity {
                g: ph.gravity,
                frame,
            },
        }
    }

    /// The tank frame the walls and the gauges see at time t with the structure at `rig`
    /// (docs/theory.md §10.1): `None` for a fixed box or a tank at rest, so that those paths are
    /// bitwise those of a fixed box.
    pub fn wall_frame(&self, t: f64, rig: RigState) -> Option<Frame> {
        let tank = self.tank.as_ref()?;
        let f = tank.frame(&tank.wall_kinematics(t, rig), self.physics.gravity);
        (!f.is_rest()).then_some(f)
    }

    /// The gravity the walls and the gauges see at time t (the case's g plus the tank frame's
    /// body force at a point at rest in the tank).
    pub fn apparent_gravity(&self, t: f64, rig: RigState) -> ApparentGravity {
        ApparentGravity {
            g: self.physics.gravity,
            frame: self.wall_frame(t, rig),
        }
    }

    /// E_w, the energy the conserving walls hold with the fluid at `pos` of masses `mass`: their
    /// pairs' store and the contact repulsion's potential (docs/theory.md §3.5); 0 for other
    /// walls. `cells` is scratch storage.
    pub fn wall_energy(
        &self,
        pos: &[Vec2],
        mass: &[f64],
        cells: &mut CellList,
    ) -> Result<f64, NeighbourError> {
        match &self.walls {
            WallModel::Dummy(dw) if dw.conserving.is_some() => {
                cells.build(pos, &self.domain, self.kernel.support())?;
                let ph = self.physics;
                // the pairs' store, and the contact repulsion's potential (§3.3, §3.5)
                let contact: f64 = self.contact.as_ref().map_or(0.0, |c| {
                    pos.iter()
                        .zip(mass)
                        .map(|(&r, &m)| m * c.potential(r))
                        .sum()
                });
                Ok(dw.stored_energy(&self.kernel, ph.rho0, ph.c0, cells, mass) + contact)
            }
            _ => Ok(0.0),
        }
    }

    /// The wall model's ghosts for a state (particle order), as the right-hand side sees them:
    /// for the diagnostics, which must see the walls as the scheme does. `cells` is scratch
    /// storage (the dummy model's fluid neighbour search).
    #[allow(clippy::too_many_arguments)]
    pub fn wall_ghosts(
        &self,
        pos: &[Vec2],
        vel: &[Vec2],
        rho: &[f64],
        mass: &[f64],
        frame: Option<Frame>,
        cells: &mut CellList,
        out: &mut Ghosts,
    ) -> Result<(), NeighbourError> {
        let p: Vec<f64> = rho.iter().map(|&r| self.physics.pressure(r)).collect();
        match &self.walls {
            WallModel::Mirror(walls) => {
                build_ghosts(walls, &self.ghost_params(frame), pos, vel, &p, mass, out);
            }
            WallModel::Dummy(dw) => {
                cells.build(pos, &self.domain, self.kernel.support())?;
                dw.extrapolate_from_particles(
                    &self.kernel,
                    &self.ghost_params(frame),
                    cells,
                    vel,
                    &p,
                    rho,
                    mass,
                    self.simd.avx2(),
                    out,
                );
            }
        }
        Ok(())
    }

    /// Evaluate the rates of all fluid particles (read them with [`Workspace::rate`]) and the
    /// summed powers, in a fixed box.
    pub fn rhs(
        &self,
        ws: &mut Workspace,
        pos: &[Vec2],
        vel: &[Vec2],
        rho: &[f64],
        mass: &[f64],
    ) -> Result<Powers, NeighbourError> {
        self.rhs_in_frame(ws, pos, vel, rho, mass, None)
    }

    /// [`Scheme::rhs`] with the walls in the tank frame `frame` ([`Scheme::wall_frame`]): the
    /// wall model extrapolates with the frame's apparent gravity. The frame's body force on the
    /// fluid itself is added afterwards ([`Scheme::apply_frame`]).
    pub fn rhs_in_frame(
        &self,
        ws: &mut Workspace,
        pos: &[Vec2],
        vel: &[Vec2],
        rho: &[f64],
        mass: &[f64],
        frame: Option<Frame>,
    ) -> Result<Powers, NeighbourError> {
        let ph = self.physics;
        let params = self.ghost_params(frame);
        let mut laps = workspace::Laps::start(ws);
        ws.fluid_p.clear();
        ws.fluid_p.extend(rho.iter().map(|&r| ph.pressure(r)));
        match &self.walls {
            WallModel::Mirror(walls) => {
                self.build_cells_and_ghosts(walls, &params, ws, pos, vel, mass)?;
                ws.gather_fluid(pos, vel, rho, mass);
                laps.lap(ws, |p| &mut p.neighbours);
            }
            WallModel::Dummy(dw) => {
                // the wall particles' state comes from the fluid: the fluid's cell list and its
                // data in cell order first
                let support = self.kernel.support();
                ws.fluid_cells.build(pos, &self.domain, support)?;
                ws.gather_fluid(pos, vel, rho, mass);
                laps.lap(ws, |p| &mut p.neighbours);
                let fs = &ws.fluid;
                let cols = FluidColumns {
                    x: &fs.x,
                    z: &fs.z,
                    ux: &fs.ux,
                    uz: &fs.uz,
                    p: &fs.p,
                    rho: &fs.rho,
                    mass: &fs.mass,
                };
                let avx2 = self.simd.avx2();
                dw.extrapolate(
                    &self.kernel,
                    &params,
                    &ws.fluid_cells,
                    &cols,
                    avx2,
                    &mut ws.ghosts,
                );
                ws.ghost_cells
                    .build(&ws.ghosts.pos, &self.domain, support)?;
                ws.ghost_reach.build(&ws.ghost_cells);
                ws.ghost.gather(&ws.ghosts, &ws.ghost_cells);
                // the conserving pair keeps p_i as it is (its exact budget needs it, §3.5)
                ws.ghost.conserving = dw.conserving.is_some();
                ws.ghost.push_only = !ws.ghost.conserving;
                ws.ghost.inv_rho0 = 1.0 / ph.rho0;
                laps.lap(ws, |p| &mut p.walls);
            }
        }
        ws.delta_drho.clear();
        ws.sgs.clear();
        ws.delta_factor = None;
        if let Some(les) = &self.les {
            // D_i with δ_ij h c0, and the eddy viscosity's terms (docs/theory.md §0.5)
            les::pass(
                ws,
                &self.kernel,
                les,
                ph.c0,
                ph.rho0,
                self.occluders.as_ref(),
            );
        } else if self.delta > 0.0 {
            // D_i with the coefficient δ h c0 (docs/theory.md §0.4)
            // (its gradients here, its diffusion in the fluid pair pass)
            let coef = self.delta * self.kernel.h * ph.c0;
            let occ = self.occluders.as_ref();
            delta::gradients(ws, &self.kernel, coef, occ, self.simd.avx2());
        }
        laps.lap(ws, |p| &mut p.delta);
        let with_delta = ws.delta_factor.is_some();
        fluid_pairs::pass(ws, &self.kernel, ph.mu, self.simd.avx2(), with_delta);
        if let Some(occ) = &self.occluders {
            fluid_pairs::cut(ws, &self.kernel, ph.mu, occ, with_delta);
        }
        laps.lap(ws, |p| &mut p.pairs);
        let pw = rates::pass(
            ws,
            &self.kernel,
            &ph,
            self.reduction,
            self.contact.as_ref(),
            self.occluders.as_ref(),
            self.simd.avx2(),
            self.faces,
        );
        laps.lap(ws, |p| &mut p.rates);
        Ok(pw)
    }

    /// The fluid cell list and, at the same time, the ghosts of the wall model, their cell list
    /// and their data in cell order (independent serial work: one thread each).
    fn build_cells_and_ghosts(
        &self,
        walls: &[crate::domain::Wall],
        params: &GhostParams,
        ws: &mut Workspace,
        pos: &[Vec2],
        vel: &[Vec2],
        mass: &[f64],
    ) -> Result<(), NeighbourError> {
        let support = self.kernel.support();
        let domain = &self.domain;
        let (fluid_p, ghosts, ghost_cells, ghost, reach) = (
            &ws.fluid_p,
            &mut ws.ghosts,
            &mut ws.ghost_cells,
            &mut ws.ghost,
            &mut ws.ghost_reach,
        );
        // The ghosts' thread, done first, helps with the fluid list's parallel passes
        // (`rayon::yield_now`) and then waits, spinning, for the build's end, so that it is
        // awake for the passes that follow (a pool thread that finds no work falls asleep and is
        // slow to wake).
        let fluid_built = AtomicBool::new(false);
        let (built, ghosts_built) = rayon::join(
            || {
                // set however the build ends (a panic included: the spinning thread must stop)
                let _done = SetOnDrop(&fluid_built);
                ws.fluid_cells.build(pos, domain, support)
            },
            || -> Result<(), NeighbourError> {
                build_ghosts(walls, params, pos, vel, fluid_p, mass, ghosts);
                ghost_cells.build(&ghosts.pos, domain, support)?;
                reach.build(ghost_cells);
                ghost.gather(ghosts, ghost_cells);
                // (when this closure runs on the caller after the fluid build, the flag is set)
                while !fluid_built.load(Ordering::Acquire) {
                    if rayon::yield_now() != Some(rayon::Yield::Executed) {
                        std::hint::spin_loop();
                    }
                }
                Ok(())
            },
        );
        built?;
        ghosts_built
    }
}
