//! `shellfrag serve`: the REST API, the WebSocket stream and the static viewer page.
//!
//! - [`registry`]: every run and its life cycle; [`run`]: one run; `queue`: the runs waiting
//!   for a worker; `persistence`: the runs under `<data-dir>/runs/<id>/`; `recovery`: what a
//!   start finds damaged there; [`status`]: a run's
//!   state.json; `data_dir`: the directory's lock and the removal of half-written files;
//!   [`sessions`]: the count of open WebSocket sessions;
//! - [`worker`]: the simulation threads (K of them, never the async workers);
//! - [`live`]: the "latest snapshot" a running simulation publishes for its stream clients,
//!   and the [`sim_core::Sink`] that publishes it;
//! - [`replay`]: the frames a run stores for its replay on the page;
//! - [`stream`]: the WebSocket sessions (one task per client, its own cursor into the log);
//! - [`api`]: the REST handlers; [`api_error`]: their JSON error answer; [`run_id`]: the
//!   run id of a path; [`retention`]: removing finished runs (on request, and the oldest
//!   over `--max-data-bytes`); `accept`: JSON or CSV by the request's `Accept`;
//! - [`settings`], [`server`]: the limits, and serving until a signal; `connections`: the
//!   accept loop with its header timeout and connection limit;
//! - sweeps ([`sweep_plan`]: what one runs; [`sweep_book`]: the sweeps and their points
//!   under `<data-dir>/sweeps/<id>/`; [`sweep_feed`]: their points into the run queue, and
//!   resuming them at start; [`sweep_results`]: their curves, F(m) and analysis;
//!   [`sweep_view`]: their JSON; [`sweeps_api`]: their handlers; [`sweep_import`]: the CLI's
//!   sweep files shown as sweeps); `body`: a request's body within its limit;
//! - [`access`]: who may use the API (the token of [`token`], the page's cookie, CORS).
//!
//! The bytes on the wire are shellfrag-wire's (docs/protocol.md); endpoints, status codes,
//! limits and defaults: docs/api.md.

mod accept;
pub mod access;
pub mod api;
pub mod api_error;
mod body;
mod connections;
mod data_dir;
mod error;
mod frames_api;
pub mod live;
mod lookup;
mod persistence;
mod queue;
mod recovery;
pub mod registry;
pub mod replay;
pub mod retention;
pub mod run;
pub mod run_id;
pub mod server;
pub mod sessions;
pub mod settings;
pub mod status;
pub mod stream;
pub mod sweep_book;
pub mod sweep_feed;
pub mod sweep_import;
pub mod sweep_plan;
pub mod sweep_results;
pub mod sweep_view;
pub mod sweeps_api;
mod sync;
pub mod token;
pub mod worker;

pub use error::ServeError;
pub use server::run;
pub use settings::Settings;
