//! The files of a run, in and out.
//!
//! - [`config`]: the one path by which a run configuration is read, for `shellfrag run`, the
//!   base of `shellfrag sweep` and the body of `POST /api/runs`: JSON text, `--set` overrides,
//!   the shape, the ranges and the limits, each failure a typed [`config::ConfigLoadError`].
//! - [`cost`]: what a run will cost (steps, series rows, recording frames and bytes), known
//!   from its config before it starts, and the limits on it.
//! - [`series`]: series.csv, its columns (from [`sim_core::Scalars::FIELDS`]), its writer and
//!   its reader.
//! - [`strict_json`]: JSON text with duplicate keys refused.
//! - [`fragments`]: fragments.json, the final fragments with their motion.
//! - [`events`]: events.json, the crack events of a run and each crack's length against time.
//! - [`export`]: `run --export`, the frames as VTK PolyData and extended XYZ.
//! - [`figure3`]: the paper's Figure 3 picture of a finished run, as SVG.
//! - [`figure3_strip`]: `run --figure3-at`, Figure 3 at chosen times as a strip of panels.
//! - [`output`]: writing files atomically, and a run's summary.json, series.csv,
//!   fragments.json, events.json and figure3.svg.

pub mod config;
pub mod cost;
pub mod events;
pub mod export;
pub mod figure3;
pub mod figure3_strip;
pub mod fragments;
pub mod output;
pub mod series;
pub mod strict_json;
