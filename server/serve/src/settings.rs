//! The server's settings: every limit, with its default and its allowed range.

use crate::error::ServeError;
use crate::token::AccessToken;
use shellfrag_files::cost::CostLimits;
use std::net::SocketAddr;
use std::path::PathBuf;

pub const DEFAULT_ADDR: &str = "127.0.0.1:3000";
pub const DEFAULT_QUEUE_LEN: usize = 64;
pub const DEFAULT_MAX_NODES: usize = 200_000;
pub const DEFAULT_MAX_TIME: f64 = 1000.0;
pub const DEFAULT_MAX_BODY_BYTES: usize = 1 << 20;
pub const DEFAULT_MAX_CLIENTS: usize = 256;
pub const DEFAULT_MAX_CONNECTIONS: usize = 1024;
pub const DEFAULT_HEADER_TIMEOUT_S: f64 = 10.0;
pub const DEFAULT_MAX_SWEEP_RUNS: usize = 10_000;

/// The settings of a server (docs/api.md lists them with their flags).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Settings {
    /// Address to listen on (port 0 picks a free port).
    pub addr: SocketAddr,
    /// Where runs are persisted.
    pub data_dir: PathBuf,
    /// Simulations running at once, 1 ..= 1024.
    pub max_concurrent: usize,
    /// Runs waiting for a free slot, 0 ..= 1000000; beyond it POST /api/runs answers 503.
    pub queue_len: usize,
    /// Largest `nodes` a POSTed config may ask for, >= 4.
    pub max_nodes: usize,
    /// Largest `max_time` (in R/c) a POSTed config may ask for, > 0.
    pub max_time: f64,
    /// Largest request body in bytes, >= 64.
    pub max_body_bytes: usize,
    /// Largest number of WebSocket stream clients at once, >= 1.
    pub max_clients: usize,
    /// Open HTTP connections at most (WebSocket streams count once upgraded as clients), >= 1.
    pub max_connections: usize,
    /// Seconds a client has to send a request's headers, idle keep-alive included, (0, 3600].
    pub header_timeout_s: f64,
    /// Largest cost of a run: time steps, series rows, recording bytes (each >= 1).
    pub cost: CostLimits,
    /// Bytes the finished runs' files may take; over it the runs that finished first are
    /// removed. `None`: unlimited (the default). >= 1.
    pub max_data_bytes: Option<u64>,
    /// Largest number of runs (values x seeds) of one sweep, >= 1.
    pub max_sweep_runs: usize,
    /// Directories of CLI sweep files shown as sweeps (`--import DIR`, repeatable).
    pub import: Vec<PathBuf>,
    /// Directory of the viewer page.
    pub web_dir: PathBuf,
    /// The token every `/api` request must show (`--token FILE` or `SHELLFRAG_TOKEN`);
    /// `None`: anyone who can connect may use the server.
    #[serde(skip)]
    pub token: Option<AccessToken>,
    /// Origins whose pages may call the API (CORS); empty: none but the server's own.
    pub allow_origins: Vec<String>,
}

impl Settings {
    /// The defaults, with the viewer page from `web_dir`: data in $XDG_DATA_HOME/shellfrag if
    /// XDG_DATA_HOME is set, else ./data; as many simulations at once as there are cores.
    pub fn defaults(web_dir: PathBuf) -> Settings {
        let cores = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1);
        let data_dir = match std::env::var_os("XDG_DATA_HOME") {
            Some(x) if !x.is_empty() => PathBuf::from(x).join("shellfrag"),
            _ => PathBuf::from("data"),
        };
        Settings {
            addr: DEFAULT_ADDR.parse().expect("valid default address"),
            data_dir,
            max_concurrent: cores,
            queue_len: DEFAULT_QUEUE_LEN,
            max_nodes: DEFAULT_MAX_NODES,
            max_time: DEFAULT_MAX_TIME,
            max_body_bytes: DEFAULT_MAX_BODY_BYTES,
            max_clients: DEFAULT_MAX_CLIENTS,
            max_connections: DEFAULT_MAX_CONNECTIONS,
            header_timeout_s: DEFAULT_HEADER_TIMEOUT_S,
            cost: CostLimits::default(),
            max_data_bytes: None,
            max_sweep_runs: DEFAULT_MAX_SWEEP_RUNS,
            import: Vec::new(),
            web_dir,
            token: None,
            allow_origins: Vec::new(),
        }
    }

    /// Checks every setting against its range.
    pub fn check(&self) -> Result<(), ServeError> {
        let bad = |flag, message: &str| {
            Err(ServeError::Setting {
                flag,
                message: message.into(),
            })
        };
        if self.max_concurrent == 0 || self.max_concurrent > 1024 {
            return bad("--max-concurrent", "must be in [1, 1024]");
        }
        if self.queue_len > 1_000_000 {
            return bad("--queue-len", "must be in [0, 1000000]");
        }
        if self.max_nodes < 4 {
            return bad("--max-nodes", "must be at least 4");
        }
        if !(self.max_time.is_finite() && self.max_time > 0.0) {
            return bad("--max-time", "must be a positive number");
        }
        if self.max_body_bytes < 64 {
            return bad("--max-body-bytes", "must be at least 64");
        }
        if self.max_clients == 0 {
            return bad("--max-clients", "must be at least 1");
        }
        if self.max_connections == 0 {
            return bad("--max-connections", "must be at least 1");
        }
        if !(self.header_timeout_s > 0.0 && self.header_timeout_s <= 3600.0) {
            return bad("--header-timeout", "must be in (0, 3600] seconds");
        }
        if self.max_sweep_runs == 0 {
            return bad("--max-sweep-runs", "must be at least 1");
        }
        if self.max_data_bytes == Some(0) {
            return bad(
                "--max-data-bytes",
                "must be at least 1 (leave it out for no limit)",
            );
        }
        for origin in &self.allow_origins {
            check_origin(origin).map_err(|message| ServeError::Setting {
                flag: "--allow-origin",
                message,
            })?;
        }
        let c = &self.cost;
        for (flag, v) in [
            ("--max-steps", c.max_steps),
            ("--max-series-rows", c.max_series_rows),
            ("--max-recording-bytes", c.max_recording_bytes),
        ] {
            if v == 0 {
                return bad(flag, "must be at least 1");
            }
        }
        Ok(())
    }
}

/// Checks an origin of `--allow-origin`: `http://` or `https://`, a host and maybe a port,
/// nothing after.
pub fn check_origin(origin: &str) -> Result<(), String> {
    let rest = origin
        .strip_prefix("http://")
        .or_else(|| origin.strip_prefix("https://"))
        .ok_or_else(|| format!("`{origin}` must start with http:// or https://"))?;
    let plain = |c: char| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | ':' | '[' | ']');
    if rest.is_empty() || !rest.chars().all(plain) {
        return Err(format!(
            "`{origin}` must be an origin: scheme, host and port only (e.g. https://example.org:8443)"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_pass_and_a_bad_setting_names_its_flag() {
        let d = Settings::defaults(PathBuf::from("web"));
        assert_eq!(d.check(), Ok(()));
        let e = Settings {
            max_concurrent: 0,
            ..d.clone()
        }
        .check()
        .unwrap_err();
        assert_eq!(e.to_string(), "--max-concurrent: must be in [1, 1024]");
        assert!(e.is_bad_input());
        assert!(Settings {
            max_time: f64::NAN,
            ..d.clone()
        }
        .check()
        .is_err());
        let e = Settings {
            max_clients: 0,
            ..d
        }
        .check()
        .unwrap_err();
        assert_eq!(e.to_string(), "--max-clients: must be at least 1");
    }

    #[test]
    fn an_origin_is_a_scheme_a_host_and_a_port() {
        assert!(check_origin("https://example.org:8443").is_ok());
        assert!(check_origin("http://[::1]:3000").is_ok());
        assert!(check_origin("example.org").is_err());
        assert!(check_origin("https://example.org/path").is_err());
        assert!(check_origin("*").is_err());
    }
}
