//! Plots and reports of sph-energy runs: PNG and SVG figures with an embedded font, the paper's
//! Table I and figures from a sweep, the plots of one run. Reads only what runs wrote.

pub mod convergence;
pub mod plots;
pub mod report;
pub mod run_curves;
pub mod run_data;
pub mod run_pictures_3d;
pub mod run_plots;
pub mod run_plots_3d;
pub mod study_report;

pub use report::report;
pub use run_plots::plot_run;
