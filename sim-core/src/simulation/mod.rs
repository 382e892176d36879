//! The simulation pipeline: setup, the time step as named stages, stop rules, sinks and the
//! summary.
//!
//! - [`setup`]: mesh, model, load, integrator and the start state from a configuration.
//! - [`step`]: one time step, `advance`, as a list of stages: integrate (forces and motion),
//!   fracture (remove the bonds that broke), account (energies, scalars, the series row).
//! - [`run`]: the loop that drives the steps, feeds the sinks and decides when to stop.
//! - [`engine`]: the [`Simulation`] type, what a run holds and what callers read of it.
//! - [`damping_start`]: when the fragment drag starts (a time, or after the plate contact).
//! - [`ledger`]: the running energy sums; [`series`]: the time series' rows; [`options`]: how a
//!   caller cancels a run and which work it may skip.
//!
//! Each stage's wall time is counted in [`StageCounters`](crate::summary::StageCounters).

mod damping_start;
mod engine;
mod ledger;
mod options;
mod run;
mod series;
mod setup;
mod step;

pub use engine::Simulation;
pub use options::{RunControl, Skips};
pub use series::SeriesRow;
pub use setup::SetupError;
