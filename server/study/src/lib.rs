//! Studies over many runs, without a server and without Rerun (so `cargo test -p
//! shellfrag-study` builds fast):
//!
//! - [`sweep_file`]: the sweep CSV and its masses file, the one writer and the one reader;
//! - [`loads`]: the swept load and its grid; [`sweep`]: running a sweep (sharded, resumable);
//!   [`refine`]: the loads added where M_max/M_tot drops most;
//! - [`analysis`]: critical points, exponents, F(m) and its collapse with bootstrap errors;
//!   [`analyze`]: an analysis written to files; [`stats`] and [`svg`]: its tools;
//!   [`stop_time`]: a run's fragments at earlier times, from its log of broken bonds;
//! - [`reproduce`]: the paper's presets and the report; [`variants`]: the model-variant study;
//! - [`compare`]: whether two sweeps hold the same physics (a build's acceptance check).
//!
//! Every entry point takes a typed spec ([`sweep::SweepSpec`], [`analyze::AnalysisSpec`],
//! [`reproduce::ReproduceSpec`]) and fails with a [`StudyError`].

pub mod analysis;
pub mod analyze;
pub mod compare;
mod error;
pub mod loads;
pub mod refine;
pub mod reproduce;
pub mod stats;
pub mod stop_time;
pub mod svg;
pub mod sweep;
pub mod sweep_file;
pub mod variants;

pub use error::StudyError;
