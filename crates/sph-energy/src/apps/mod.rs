//! Case apps: families of cases that know more than a case file says (the PySPH and SPHinXsys
//! habit). An app builds its cases from its own parameters, owns their references and the
//! paper's values, and hooks into the run driver, which calls [`app_of`] and knows no case by
//! name. A new app goes in a module here and in [`APPS`].

pub mod spheric2;
pub mod standing_wave;

use crate::analytic::RootError;
use crate::case::Case;
use std::path::Path;
use thiserror::Error;

/// What an app hook can fail with.
#[derive(Debug, Error)]
pub enum AppError {
    #[error("linear reference: {0}")]
    Reference(#[from] RootError),
    #[error("writing {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

/// A family of cases with its own knowledge, called by the run driver.
pub trait CaseApp: Sync {
    /// The app's name (its table in a case file).
    fn name(&self) -> &'static str;
    /// Whether `case` belongs to this app.
    fn owns(&self, case: &Case) -> bool;
    /// Called when a new run of `case` starts in `dir`, before its first step: the app writes
    /// what it has beside the run (reference series).
    fn on_start(&self, case: &Case, dir: &Path) -> Result<(), AppError>;
}

/// Every app.
pub static APPS: &[&dyn CaseApp] = &[&standing_wave::App];

/// The app that owns `case`, if any.
pub fn app_of(case: &Case) -> Option<&'static dyn CaseApp> {
    APPS.iter().copied().find(|a| a.owns(case))
}
