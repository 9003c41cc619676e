//! One step of the run: the RK4 step and its failures, the health policy, the step's books,
//! the energy rows; and what happens between steps (checkpoints, interruption).

use super::{Driver, Stepper};
use crate::case::{Action, HealthSpec, MAX_STEPS};
use crate::diagnostics::dissipation::Convention;
use crate::integrator::StepInfo;
use crate::output::snapshot::write_snapshot;
use crate::run::book::Pending;
use crate::run::health::{
    Check, Monitors, budget_violations, first_non_finite, monitors, plate_crossing, violations,
};
use crate::run::rows::energy_row;
use crate::run::{CheckpointEvery, LAST_GOOD, Observer, Progress, RunError, io_err};
use std::sync::atomic::Ordering;
use std::time::Instant;

impl Driver<'_> {
    /// One RK4 step with its health checks and outputs.
    pub(super) fn step(&mut self, obs: &mut dyn Observer) -> Result<(), RunError> {
        let eps_t = self.eps_t();
        let target = self
            .energy_time(self.book.k_e)
            .min(self.snap_time(self.book.k_s))
            .min(self.t_end());
        let step_no = self.book.steps + 1;
        let info = self.advance(target - self.state.t, step_no)?;
        self.check_particles(step_no, obs)?;
        self.book_step(&info)?;
        if (self.state.t - target).abs() <= eps_t.max(1e-9 * info.dt) {
            self.state.t = target; // land exactly on the output time
        }
        let mon = monitors(&self.state, &self.setup.scheme);
        let b = &mut self.book;
        b.max_mach = b.max_mach.max(mon.max_mach);
        b.max_rho_dev = b.max_rho_dev.max(mon.max_rho_dev);
        if self.state.t >= self.energy_time(self.book.k_e) - eps_t {
            self.energy_row_due(step_no, mon, obs)?;
        }
        if self.probes_due() {
            self.gauges
                .row(&self.setup.scheme, &self.state, self.book.steps)?;
        }
        if self.state.t >= self.snap_time(self.book.k_s) - eps_t {
            self.snapshot(self.book.k_s)?;
            self.book.k_s += 1;
        }
        obs.progress(&Progress {
            t: self.state.t,
            t_end: self.t_end(),
            step: step_no,
            dt: info.dt,
            wall_seconds: self.book.wall + self.started.elapsed().as_secs_f64(),
            residual: self.book.last.residual,
        });
        Ok(())
    }

    /// The RK4 step itself, up to `dt_max`, with its failures: a step that fails or leaves a
    /// state that is not finite or a time step below the floor stops the run with the last good
    /// state kept (a tank motion that is not finite is named as the cause).
    fn advance(&mut self, dt_max: f64, step_no: u64) -> Result<StepInfo, RunError> {
        self.prev.clone_from(&self.state);
        let ctl = &self.setup.control;
        let result = match &mut self.stepper {
            Stepper::Fast => self.rk.step(
                &self.setup.scheme,
                &mut self.ws,
                &mut self.state,
                ctl,
                dt_max,
            ),
            Stepper::Plain { scheme, ws, stages } => {
                crate::integrator::nd::step(scheme, ws, stages, &mut self.state, ctl, dt_max)
            }
            Stepper::Ranks(r) => r.step(&mut self.state, ctl, dt_max, true).map(|s| s.0),
        };
        // a tank motion that is not finite is named as the cause, rather than the particles it
        // carries (at the step's start, its stages and its end)
        let tank_fault = |d: &Self| {
            let tank = d.setup.scheme.tank.as_ref()?;
            let h = d.setup.control.max_dt.min(dt_max);
            let (t0, t1) = (d.prev.t, d.state.t.max(d.prev.t));
            [t0, t0 + 0.5 * h, t0 + h, t1]
                .into_iter()
                .filter(|t| t.is_finite())
                .find_map(|t| tank.not_finite(t, d.prev.rig))
                .or_else(|| tank.not_finite(t1, d.state.rig))
        };
        let info = match result {
            Ok(info) => info,
            Err(source) => {
                let t = self.prev.t;
                let reason = tank_fault(self).unwrap_or_else(|| source.to_string());
                let kept = self.keep_last_good();
                return Err(RunError::Stopped {
                    step: step_no,
                    t,
                    reason,
                    kept,
                });
            }
        };
        // health: never carry on from (or write) a state that is not finite
        if let Some(reason) = tank_fault(self).filter(|_| first_non_finite(&self.state).is_some()) {
            let t = self.state.t;
            let kept = self.keep_last_good();
            return Err(RunError::Stopped {
                step: step_no,
                t,
                reason,
                kept,
            });
        }
        if let Some((i, what)) = first_non_finite(&self.state) {
            let (t, id) = (self.state.t, self.state.id[i]);
            let kept = self.keep_last_good();
            return Err(RunError::NonFinite {
                step: step_no,
                t,
                id,
                what,
                kept,
            });
        }
        let floor = self.t_end() / MAX_STEPS;
        if info.dt < floor {
            let t = self.state.t;
            let kept = self.keep_last_good();
            return Err(RunError::Stopped {
                step: step_no,
                t,
                reason: format!(
                    "the time step collapsed to {:e}, below the floor t_end/{MAX_STEPS:e} = \
                     {floor:e} (max|a| = {:e})",
                    info.dt, info.powers.max_acc
                ),
                kept,
            });
        }
        Ok(info)
    }

    /// The health checks of the particles after a good step, acted on as `[health]` says.
    fn check_particles(&mut self, step_no: u64, obs: &mut dyn Observer) -> Result<(), RunError> {
        let ph = self.setup.scheme.physics;
        let hl = self.case.health;
        for v in violations(
            &self.state,
            &ph,
            &self.setup.scheme.domain,
            self.setup.scheme.walls(),
            &hl,
        ) {
            let (what, limit) = (v.check.what(), v.check.limit(&hl));
            let place = &v.place;
            let reason = format!(
                "particle id {} has {what} {:.6e}, beyond {limit}{place}",
                self.state.id[v.index], v.value
            );
            self.act_on(v.check, &hl, step_no, reason, obs)?;
        }
        if hl.on_escape != crate::case::Action::Ignore
            && let Some((i, place)) =
                plate_crossing(&self.prev, &self.state, self.setup.scheme.walls())
        {
            let reason = format!(
                "particle id {} has crossed a plate, beyond its edge (health.on_escape){place}",
                self.state.id[i]
            );
            self.act_on(Check::Escape, &hl, step_no, reason, obs)?;
        }
        Ok(())
    }

    /// Book a good step: its counters, and the pending energy row with the powers that the
    /// step's first stage evaluated at the row's time.
    fn book_step(&mut self, info: &StepInfo) -> Result<(), RunError> {
        // the step is good: book it
        let b = &mut self.book;
        b.steps += 1;
        b.rhs_evals += 4;
        b.pairs += info.pairs;
        b.min_dt = b.min_dt.min(info.dt);
        b.max_dt = b.max_dt.max(info.dt);
        let csv_path = self.cfg.out_dir.join("energy.csv");
        if let Some(p) = b.pending.take() {
            // the first stage of this step evaluated the powers at the row's time
            self.csv
                .row(
                    &energy_row(
                        &p.e,
                        &info.powers,
                        &p.m,
                        p.d.as_ref(),
                        self.case.energy_groups(),
                        info.tank.as_ref(),
                    )
                    .cells(),
                )
                .map_err(io_err(&csv_path))?;
        }
        Ok(())
    }

    /// An energy row is due: the energies, the budget's checks, the decomposition's sample,
    /// the row held until the next step's powers, and the gauges.
    fn energy_row_due(
        &mut self,
        step_no: u64,
        mon: Monitors,
        obs: &mut dyn Observer,
    ) -> Result<(), RunError> {
        let (ph, hl) = (self.setup.scheme.physics, self.case.health);
        let mut e = self.origin.energies(&self.state, &ph, &mut self.book.scale);
        if self.case.has_held() {
            let s = &self.state;
            let e_w = self
                .setup
                .scheme
                .wall_energy(&s.pos, &s.mass, &mut self.wall_cells)
                .map_err(|source| RunError::Neighbours {
                    step: step_no,
                    t: s.t,
                    source,
                })?;
            e.e_w = e_w - self.wall_e0;
        }
        if self.state.t >= self.budget_from {
            for (check, value, why) in budget_violations(&e, self.book.scale.value(), &hl) {
                let (what, limit) = (check.what(), check.limit(&hl));
                let reason = format!("{what} {value:.4e}, beyond {limit}{why}");
                self.act_on(check, &hl, step_no, reason, obs)?;
            }
        }
        let d = self.sample()?;
        let b = &mut self.book;
        b.max_res = b.max_res.max(e.residual.abs());
        b.max_res_i = b.max_res_i.max(e.residual_internal.abs());
        b.last = e;
        b.last_dec = d;
        b.pending = Some(Pending { e, m: mon, d });
        b.k_e += 1;
        if self.case.time.probe_interval.is_none() {
            self.gauges
                .row(&self.setup.scheme, &self.state, self.book.steps)?;
        }
        Ok(())
    }

    /// With `time.probe_interval`, whether the step just taken (from `prev`) reached or crossed
    /// a multiple of it: the gauges are then read without the step having been cut for them.
    fn probes_due(&self) -> bool {
        match self.case.time.probe_interval {
            None => false,
            Some(0.0) => true,
            Some(pi) => {
                let k = |t: f64| (t / pi + 1e-9).floor();
                k(self.state.t) > k(self.prev.t)
            }
        }
    }

    /// What a crossed `[health]` limit does, as the case sets it: nothing, a warning (once per
    /// kind, recorded in the summary), or the end of the run with the last good state kept.
    fn act_on(
        &mut self,
        check: Check,
        hl: &HealthSpec,
        step: u64,
        reason: String,
        obs: &mut dyn Observer,
    ) -> Result<(), RunError> {
        match check.action(hl) {
            Action::Ignore => Ok(()),
            Action::Warn => {
                if !self.book.warned[check.index()] {
                    self.book.warned[check.index()] = true;
                    let msg = format!(
                        "step {step}, t = {}: {reason}",
                        crate::text::num(self.state.t)
                    );
                    obs.warn(&format!("{msg} (warned once per kind)"));
                    self.book.warnings.push(msg);
                }
                Ok(())
            }
            Action::Stop => {
                let t = self.state.t;
                let kept = self.keep_last_good();
                Err(RunError::Stopped {
                    step,
                    t,
                    reason,
                    kept,
                })
            }
        }
    }

    /// The step went bad: go back to the last good state, keep it as a snapshot and a
    /// checkpoint, and describe where they are.
    fn keep_last_good(&mut self) -> String {
        std::mem::swap(&mut self.state, &mut self.prev);
        let mut kept = Vec::new();
        let snap_dir = self.dir().join("snapshots");
        let snap = snap_dir.join(LAST_GOOD);
        let diag_ok = self.cfg.decomposition
            && self
                .diag
                .evaluate(&self.setup.scheme, &self.state, Convention::Standard)
                .is_ok();
        let s = &self.setup.scheme;
        let written = crate::output::ensure_real_dir(&snap_dir).and_then(|_| {
            write_snapshot(
                &snap,
                &s.domain,
                &s.physics,
                &self.state,
                diag_ok.then_some((&self.diag.fields, &[][..])),
            )
        });
        match written {
            Ok(()) => kept.push(snap.display().to_string()),
            Err(e) => kept.push(format!("(snapshot not written: {e})")),
        }
        match self.write_checkpoint(&self.state) {
            Ok(p) => kept.push(p.display().to_string()),
            Err(e) => kept.push(format!("(checkpoint not written: {e})")),
        }
        format!(
            "last good state (step {}, t = {}) kept in {}",
            self.book.steps,
            crate::text::num(self.state.t),
            kept.join(" and ")
        )
    }

    /// Periodic checkpoints and the interruption flag, between steps.
    pub(super) fn between_steps(&mut self) -> Result<(), RunError> {
        let due = match self.cfg.checkpoint_every {
            Some(CheckpointEvery::Simulated(_)) => {
                self.state.t >= self.next_checkpoint_t - self.eps_t()
            }
            Some(CheckpointEvery::Wall(s)) => self.last_checkpoint.elapsed().as_secs_f64() >= s,
            None => false,
        };
        if due && self.state.t < self.t_end() - self.eps_t() {
            self.write_checkpoint(&self.state)?;
            self.last_checkpoint = Instant::now();
            self.next_checkpoint_t = self.next_checkpoint_after(self.state.t);
        }
        if let Some(flag) = &self.cfg.interrupt
            && flag.load(Ordering::SeqCst)
        {
            let path = self.write_checkpoint(&self.state)?;
            return Err(RunError::Interrupted {
                step: self.book.steps,
                t: self.state.t,
                checkpoint: path.display().to_string(),
                dir: self.dir().display().to_string(),
            });
        }
        Ok(())
    }
}
