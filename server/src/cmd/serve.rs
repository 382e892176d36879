//! `shellfrag serve` (also the default without a sub-command): its options, resolved into the
//! server's [`Settings`].

use crate::error::CliError;
use shellfrag_files::cost::CostLimits;
use shellfrag_serve::token::AccessToken;
use shellfrag_serve::{ServeError, Settings};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

/// The environment variable that may hold the access token (instead of `--token FILE`).
const TOKEN_VARIABLE: &str = "SHELLFRAG_TOKEN";

/// Options of `shellfrag serve`.
#[derive(clap::Args, Debug, Default, Clone)]
pub struct ServeArgs {
    /// Address to listen on (port 0 picks a free port; the address is printed).
    #[arg(long)]
    pub addr: Option<SocketAddr>,
    /// Where runs are persisted (default: $XDG_DATA_HOME/shellfrag if XDG_DATA_HOME is set,
    /// else ./data).
    #[arg(long)]
    pub data_dir: Option<PathBuf>,
    /// Simulations running at once (default: the number of cores).
    #[arg(long)]
    pub max_concurrent: Option<usize>,
    /// Runs waiting for a free slot; beyond it POST /api/runs answers 503 (default 64).
    #[arg(long)]
    pub queue_len: Option<usize>,
    /// Largest `nodes` a POSTed config may ask for (default 200000).
    #[arg(long)]
    pub max_nodes: Option<usize>,
    /// Largest `max_time` (in R/c) a POSTed config may ask for (default 1000).
    #[arg(long)]
    pub max_time: Option<f64>,
    /// Largest request body in bytes (default 1048576).
    #[arg(long)]
    pub max_body_bytes: Option<usize>,
    /// Largest number of WebSocket stream clients at once (default 256).
    #[arg(long)]
    pub max_clients: Option<usize>,
    /// Largest number of open HTTP connections; further ones are closed at once (default 1024).
    #[arg(long)]
    pub max_connections: Option<usize>,
    /// Seconds a client has to send a request's headers, idle keep-alive time included
    /// (default 10).
    #[arg(long)]
    pub header_timeout: Option<f64>,
    /// Largest number of time steps a run may need, known from its config (default 10000000).
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Largest number of series rows a run may produce (default 200000).
    #[arg(long)]
    pub max_series_rows: Option<u64>,
    /// Largest recording a run may write, in bytes (default 4294967296).
    #[arg(long)]
    pub max_recording_bytes: Option<u64>,
    /// Bytes the finished runs may take on disk; beyond it the runs that finished first are
    /// removed, never a queued or running one (default: no limit).
    #[arg(long)]
    pub max_data_bytes: Option<u64>,
    /// Largest number of runs (values x seeds) one sweep may have (default 10000).
    #[arg(long)]
    pub max_sweep_runs: Option<usize>,
    /// A directory of sweep files written by `shellfrag sweep` or `reproduce` (NAME.csv with
    /// NAME.masses.jsonl), shown as sweeps; repeatable.
    #[arg(long, value_name = "DIR")]
    pub import: Vec<PathBuf>,
    /// Directory of the viewer page (default: the web/ directory of the source tree).
    #[arg(long)]
    pub web_dir: Option<PathBuf>,
    /// File holding the access token every API request, stream and download must show
    /// (16 or more visible characters, e.g. from `openssl rand -hex 32`; default: the token
    /// in $SHELLFRAG_TOKEN, if set; else none).
    #[arg(long, value_name = "FILE")]
    pub token: Option<PathBuf>,
    /// An origin whose pages may call the API (CORS), e.g. https://example.org; repeatable
    /// (default: none).
    #[arg(long, value_name = "ORIGIN")]
    pub allow_origin: Vec<String>,
    /// Do not run `npm install` in the web directory when node_modules is missing.
    #[arg(long)]
    pub no_npm_install: bool,
}

impl ServeArgs {
    /// The settings: each option given, else its default.
    fn settings(&self) -> Result<Settings, ServeError> {
        let web = Path::new(env!("CARGO_MANIFEST_DIR")).join("../web");
        let d = Settings::defaults(self.web_dir.clone().unwrap_or(web));
        Ok(Settings {
            addr: self.addr.unwrap_or(d.addr),
            data_dir: self.data_dir.clone().unwrap_or(d.data_dir),
            max_concurrent: self.max_concurrent.unwrap_or(d.max_concurrent),
            queue_len: self.queue_len.unwrap_or(d.queue_len),
            max_nodes: self.max_nodes.unwrap_or(d.max_nodes),
            max_time: self.max_time.unwrap_or(d.max_time),
            max_body_bytes: self.max_body_bytes.unwrap_or(d.max_body_bytes),
            max_clients: self.max_clients.unwrap_or(d.max_clients),
            max_connections: self.max_connections.unwrap_or(d.max_connections),
            header_timeout_s: self.header_timeout.unwrap_or(d.header_timeout_s),
            cost: CostLimits {
                max_steps: self.max_steps.unwrap_or(d.cost.max_steps),
                max_series_rows: self.max_series_rows.unwrap_or(d.cost.max_series_rows),
                max_recording_bytes: self
                    .max_recording_bytes
                    .unwrap_or(d.cost.max_recording_bytes),
            },
            max_data_bytes: self.max_data_bytes.or(d.max_data_bytes),
            max_sweep_runs: self.max_sweep_runs.unwrap_or(d.max_sweep_runs),
            import: self.import.clone(),
            web_dir: d.web_dir,
            token: self.token()?,
            allow_origins: self.allow_origin.clone(),
        })
    }

    /// The token of `--token FILE`, else of $SHELLFRAG_TOKEN; both at once is an error.
    fn token(&self) -> Result<Option<AccessToken>, ServeError> {
        let var = std::env::var(TOKEN_VARIABLE).ok().filter(|v| !v.is_empty());
        match (&self.token, var) {
            (Some(_), Some(_)) => Err(ServeError::Setting {
                flag: "--token",
                message: format!("give the token by --token or by {TOKEN_VARIABLE}, not both"),
            }),
            (Some(file), None) => AccessToken::from_file(file).map(Some),
            (None, Some(v)) => AccessToken::parse(&v, TOKEN_VARIABLE).map(Some),
            (None, None) => Ok(None),
        }
    }
}

pub fn main(args: ServeArgs) -> Result<(), CliError> {
    // The page's modules are installed only into the source tree's own web/ directory.
    let npm_install = args.web_dir.is_none() && !args.no_npm_install;
    Ok(shellfrag_serve::run(args.settings()?, npm_install)?)
}
