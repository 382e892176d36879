//! Analysis of sweeps: averages with error bars, critical points, exponents, the mass
//! distribution and its data collapse, with bootstrap errors over realizations. The method is
//! documented in docs/analysis.md.
//!
//! - [`options`]: the analysis's choices (fit windows, bins, bootstrap).
//! - [`dataset`]: runs of one kind and size as loads x realizations; averages and F(m).
//! - [`critical`]: the critical load and the exponents of the branches beside it.
//! - [`mass_distribution`]: the exponent tau of F(m) and the data collapse.
//! - [`transition`]: continuous or abrupt, from how M_max/M_tot falls.
//! - [`bootstrap`]: the whole analysis of a dataset with its bootstrap errors.
//! - [`result`], [`checks`]: what it finds, and the paper's qualitative facts as checks.
//! - [`figures`]: the paper's figures from the results.
//! - [`finite_size`], [`across_sizes`]: scaling over the sizes N of one kind; [`bimodality`]: one population of
//!   M_max/M_tot at a load, or two; [`pseudo_critical`]: each size's own transition point and
//!   its drift with N; [`size_figures`]: their figures.
//!
//! The submodules import each other by path, never through this file, which only re-exports.

pub mod across_sizes;
pub mod bimodality;
pub mod bootstrap;
pub mod checks;
pub mod critical;
pub mod dataset;
pub mod figures;
pub mod finite_size;
pub mod mass_distribution;
pub mod options;
pub mod pseudo_critical;
pub mod result;
pub mod scaling;
pub mod size_figures;
pub mod transition;
pub mod windows;

pub use bootstrap::analyze_dataset;
pub use critical::Side;
pub use dataset::{datasets, Dataset};
pub use options::Options;
pub use result::{DatasetResult, Estimate};
