//! Reading a run configuration from a file plus `--set key=value` overrides, with the memory
//! check that keeps a too-large N from being attempted.

use crate::CliError;
use sim_core::config::{apply_override, ConfigError, RunConfig};

/// Parses JSON text plus overrides into a validated config.
pub fn parse_config(text: &str, overrides: &[String]) -> Result<RunConfig, ConfigError> {
    let mut value: serde_json::Value = serde_json::from_str(text).map_err(|e| ConfigError {
        field: "config".into(),
        message: format!("not valid JSON: {e}"),
    })?;
    if !value.is_object() {
        return Err(ConfigError {
            field: "config".into(),
            message: "must be a JSON object".into(),
        });
    }
    for o in overrides {
        apply_override(&mut value, o)?;
    }
    let cfg = RunConfig::from_value(value)?;
    check_memory(&cfg)?;
    Ok(cfg)
}

/// Available memory in bytes (MemAvailable from /proc/meminfo), if known.
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Refuses a config whose estimated memory exceeds what the machine has free.
pub fn check_memory(cfg: &RunConfig) -> Result<(), ConfigError> {
    let need = cfg.estimated_memory_bytes();
    if let Some(avail) = available_memory() {
        if need > avail {
            let max_nodes = RunConfig::max_nodes_for_memory(avail);
            return Err(ConfigError {
                field: "nodes".into(),
                message: format!(
                    "{} nodes need about {} MiB but only {} MiB are available; allowed: 4 ..= {}",
                    cfg.nodes,
                    need >> 20,
                    avail >> 20,
                    max_nodes
                ),
            });
        }
    }
    Ok(())
}

/// Reads the config file (or `{}` if none) and applies overrides.
pub fn load_config(
    path: Option<&std::path::Path>,
    overrides: &[String],
) -> Result<RunConfig, CliError> {
    let text = match path {
        Some(p) => std::fs::read_to_string(p)
            .map_err(|e| CliError::bad_input(format!("--config {}: {e}", p.display())))?,
        None => "{}".to_string(),
    };
    parse_config(&text, overrides).map_err(|e| CliError::bad_input(e.to_string()))
}
