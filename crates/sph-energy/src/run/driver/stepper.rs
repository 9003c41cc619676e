//! Where a 2D run's steps are taken: the vectorised passes (the default), the plain
//! n-dimensional form on this process (`--plain`), or that form over the ranks of a domain
//! decomposition (docs/architecture.md, "the decomposition").

use super::Driver;
use crate::comm::Comm;
use crate::integrator::nd::StagesNd;
use crate::run::RunError;
use crate::run::ranks::{Ranks, StartCase, abort_followers};
use crate::scheme::nd::{SchemeNd, WorkspaceNd};

/// Where a 2D run's steps are taken.
pub(in crate::run) enum Stepper<'c> {
    /// The vectorised passes (`integrator::Cpu`), the default.
    Fast,
    /// The plain n-dimensional form on this process (`--plain`): the reference of a run over
    /// ranks.
    Plain {
        scheme: Box<SchemeNd<2>>,
        ws: Box<WorkspaceNd<2>>,
        stages: Box<StagesNd<2>>,
    },
    /// The plain form over the ranks of a domain decomposition (the whole state gathered on
    /// rank 0 at every step, for the health checks).
    Ranks(Box<Ranks<'c, 2>>),
}

impl<'c> Driver<'c> {
    /// Take the steps in the plain form (`plain`), or over the ranks of `comm` (rank 0 starting
    /// the others at the driver's state).
    pub(in crate::run) fn use_stepper(
        &mut self,
        plain: bool,
        comm: Option<&'c dyn Comm>,
    ) -> Result<(), RunError> {
        if !plain && comm.is_none() {
            return Ok(());
        }
        let nd = SchemeNd::plain_of(&self.setup.scheme).map_err(RunError::Backend);
        let nd = match (nd, comm) {
            (Ok(nd), _) => nd,
            (Err(e), Some(c)) => {
                abort_followers(c);
                return Err(e);
            }
            (Err(e), None) => return Err(e),
        };
        self.stepper = match comm {
            None => Stepper::Plain {
                scheme: Box::new(nd),
                ws: Box::default(),
                stages: Box::default(),
            },
            Some(c) => {
                let threshold =
                    (self.cfg.imbalance).unwrap_or(crate::integrator::dist::DEFAULT_IMBALANCE);
                let books = (threshold, self.book.steps);
                let start = StartCase::TwoD(&self.case);
                Stepper::Ranks(Box::new(Ranks::start(c, &nd, start, &self.state, books)?))
            }
        };
        Ok(())
    }

    /// The other ranks told the run is over (a run over ranks).
    pub(in crate::run) fn stop_ranks(&mut self) {
        if let Stepper::Ranks(r) = &mut self.stepper {
            r.stop();
        }
    }

    /// How the decomposition went (a run over ranks).
    pub(in crate::run) fn ranks_report(
        &self,
    ) -> Option<crate::integrator::dist::DecompositionReport> {
        match &self.stepper {
            Stepper::Ranks(r) => Some(r.report()),
            _ => None,
        }
    }
}
