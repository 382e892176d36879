//! The one way a run configuration is read: JSON text (a file, `{}` without one, or a request
//! body), then the `--set key=value` overrides, then the shape (types and field names, by
//! serde), then the ranges ([`RunConfig::validate`]), then the limits (this machine's memory and
//! a server's `--max-nodes` / `--max-time` and its cost limits, [`crate::cost`]). Each step fails with its own
//! [`ConfigLoadError`] variant, naming the field: the CLI exits with code 2 on any of them, the
//! REST API answers 400 for the text and the shape, 422 for the ranges and the limits.

use crate::cost::{CostLimits, RunCost};
use sim_core::config::{
    apply_override, format_number, with_product_defaults, ConfigError, RunConfig,
};
use std::path::{Path, PathBuf};

/// Why a configuration was refused, by the step that refused it.
#[derive(Clone, Debug, PartialEq)]
pub enum ConfigLoadError {
    /// The `--config` file could not be read.
    Read { path: PathBuf, message: String },
    /// The text is not UTF-8, not JSON, or not a JSON object (field `config`).
    Syntax(ConfigError),
    /// A `--set` override is malformed.
    Override(ConfigError),
    /// A field has the wrong type, does not exist, or its value does not fit its type.
    Shape(ConfigError),
    /// A value is outside its allowed range.
    Range(ConfigError),
    /// Over a limit of this machine (memory) or of the server (`--max-nodes`, `--max-time`).
    Limit(ConfigError),
}

impl ConfigLoadError {
    /// The field the error names (`config` for the text as a whole, `--config` for the file).
    pub fn field(&self) -> &str {
        match self {
            ConfigLoadError::Read { .. } => "--config",
            ConfigLoadError::Syntax(e)
            | ConfigLoadError::Override(e)
            | ConfigLoadError::Shape(e)
            | ConfigLoadError::Range(e)
            | ConfigLoadError::Limit(e) => &e.field,
        }
    }

    /// What is wrong and what is allowed, without the field.
    pub fn message(&self) -> &str {
        match self {
            ConfigLoadError::Read { message, .. } => message,
            ConfigLoadError::Syntax(e)
            | ConfigLoadError::Override(e)
            | ConfigLoadError::Shape(e)
            | ConfigLoadError::Range(e)
            | ConfigLoadError::Limit(e) => &e.message,
        }
    }

    /// Whether the text or its shape is wrong (rather than a value): HTTP 400 rather than 422.
    pub fn is_malformed(&self) -> bool {
        matches!(
            self,
            ConfigLoadError::Read { .. }
                | ConfigLoadError::Syntax(_)
                | ConfigLoadError::Override(_)
                | ConfigLoadError::Shape(_)
        )
    }
}

impl std::fmt::Display for ConfigLoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ConfigLoadError::Read { path, message } => {
                write!(f, "--config {}: {message}", path.display())
            }
            _ => write!(f, "{}: {}", self.field(), self.message()),
        }
    }
}

impl std::error::Error for ConfigLoadError {}

/// Limits a server puts on the configs it accepts, beyond the configs' own ranges.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Limits {
    /// Largest `nodes` (`--max-nodes`).
    pub max_nodes: Option<usize>,
    /// Largest `max_time` in R/c (`--max-time`).
    pub max_time: Option<f64>,
    /// Largest cost: steps, series rows, recording bytes (`--max-steps`, ...).
    pub cost: Option<CostLimits>,
}

fn error(field: &str, message: String) -> ConfigError {
    ConfigError {
        field: field.into(),
        message,
    }
}

/// The text of a `--config` file, or `{}` (every default) without one.
pub fn read_config_file(path: Option<&Path>) -> Result<String, ConfigLoadError> {
    match path {
        Some(p) => std::fs::read_to_string(p).map_err(|e| ConfigLoadError::Read {
            path: p.to_path_buf(),
            message: e.to_string(),
        }),
        None => Ok("{}".into()),
    }
}

/// A request body as text.
pub fn body_text(bytes: &[u8]) -> Result<&str, ConfigLoadError> {
    std::str::from_utf8(bytes)
        .map_err(|e| ConfigLoadError::Syntax(error("config", format!("not UTF-8: {e}"))))
}

/// JSON text (an object) with the overrides applied, not yet checked against the fields.
pub fn config_value(
    text: &str,
    overrides: &[String],
) -> Result<serde_json::Value, ConfigLoadError> {
    let syntax = |m: String| ConfigLoadError::Syntax(error("config", m));
    let mut value: serde_json::Value =
        crate::strict_json::parse(text).map_err(|e| syntax(format!("not valid JSON: {e}")))?;
    if !value.is_object() {
        return Err(syntax("must be a JSON object".into()));
    }
    for o in overrides {
        apply_override(&mut value, o).map_err(ConfigLoadError::Override)?;
    }
    Ok(value)
}

/// The typed config of a JSON value: every field of the right type and known, the missing
/// ones at their defaults; the ranges are not checked yet (a sweep's base has no load of its
/// own, so it is checked only once the load is put in, by [`check_config`]).
pub fn config_shape(value: serde_json::Value) -> Result<RunConfig, ConfigLoadError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." { "config".into() } else { path };
        ConfigLoadError::Shape(error(&field, clip_quoted(&e.inner().to_string())))
    })
}

/// The ranges of every field, then the limits: `limits`, and the memory this machine has free.
pub fn check_config(cfg: &RunConfig, limits: &Limits) -> Result<(), ConfigLoadError> {
    cfg.validate().map_err(ConfigLoadError::Range)?;
    let limit = |field: &str, m: String| Err(ConfigLoadError::Limit(error(field, m)));
    if let Some(max) = limits.max_nodes.filter(|&m| cfg.nodes > m) {
        return limit(
            "nodes",
            format!(
                "this server accepts at most {max} nodes (--max-nodes), got {}",
                cfg.nodes
            ),
        );
    }
    if let Some(max) = limits.max_time.filter(|&m| cfg.max_time > m) {
        return limit(
            "max_time",
            format!(
                "this server accepts max_time <= {} R/c (--max-time), got {}",
                format_number(max),
                format_number(cfg.max_time)
            ),
        );
    }
    check_memory(cfg).map_err(ConfigLoadError::Limit)?;
    match &limits.cost {
        Some(c) => RunCost::estimate(cfg)
            .check(cfg, c)
            .map_err(ConfigLoadError::Limit),
        None => Ok(()),
    }
}

/// The whole path: text, overrides, shape, ranges, limits; a field left out gets the library's
/// default ([`RunConfig::default`], the paper's springs: what the studies build on).
pub fn load_config(
    text: &str,
    overrides: &[String],
    limits: &Limits,
) -> Result<RunConfig, ConfigLoadError> {
    let cfg = config_shape(config_value(text, overrides)?)?;
    check_config(&cfg, limits)?;
    Ok(cfg)
}

/// The whole path of a run the CLI's `run` or the API is asked for: as [`load_config`], but a
/// top-level field left out gets the product's default (configs/paper-impact.json, the
/// crack-forming model), after the overrides.
pub fn load_product_config(
    text: &str,
    overrides: &[String],
    limits: &Limits,
) -> Result<RunConfig, ConfigLoadError> {
    let mut value = config_value(text, overrides)?;
    with_product_defaults(&mut value).map_err(ConfigLoadError::Syntax)?;
    let cfg = config_shape(value)?;
    check_config(&cfg, limits)?;
    Ok(cfg)
}

/// Longest quoted input an error message repeats in full.
const MAX_QUOTED_CHARS: usize = 40;

/// `message` with each quoted part (`"..."` or `` `...` ``, as serde quotes the input it
/// refuses) longer than [`MAX_QUOTED_CHARS`] cut to its start and its length: an error must
/// not send a megabyte string back to whoever sent it.
pub fn clip_quoted(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(1024));
    let mut rest = message;
    while let Some(open) = rest.find(['"', '`']) {
        let quote = rest[open..].chars().next().unwrap_or('"');
        let Some(len) = rest[open + 1..].find(quote) else {
            break;
        };
        let inner = &rest[open + 1..open + 1 + len];
        out.push_str(&rest[..=open]);
        let chars = inner.chars().count();
        if chars > MAX_QUOTED_CHARS {
            out.extend(inner.chars().take(MAX_QUOTED_CHARS));
            out.push_str(&format!("...{quote} ({chars} characters)"));
        } else {
            out.push_str(inner);
            out.push(quote);
        }
        rest = &rest[open + 2 + len..];
    }
    out.push_str(rest);
    out
}

/// Available memory in bytes (MemAvailable from /proc/meminfo), if known.
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Refuses a config whose estimated memory exceeds what the machine has free.
fn check_memory(cfg: &RunConfig) -> Result<(), ConfigError> {
    let need = cfg.estimated_memory_bytes();
    if let Some(avail) = available_memory() {
        if need > avail {
            let max_nodes = RunConfig::max_nodes_for_memory(avail);
            return Err(error(
                "nodes",
                format!(
                    "{} nodes need about {} MiB but only {} MiB are available; allowed: 4 ..= {}",
                    cfg.nodes,
                    need >> 20,
                    avail >> 20,
                    max_nodes
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_quoted_input_is_cut_in_an_error_message() {
        let long = "x".repeat(100_000);
        let m = super::clip_quoted(&format!("invalid type: string \"{long}\", expected f64"));
        let want = format!(
            "invalid type: string \"{}...\" (100000 characters), expected f64",
            "x".repeat(40)
        );
        assert_eq!(m, want);
        assert_eq!(
            super::clip_quoted("unknown field `ab`, expected `c`"),
            "unknown field `ab`, expected `c`"
        );
        assert_eq!(super::clip_quoted("a \"b"), "a \"b");
    }

    fn load(text: &str, overrides: &[&str]) -> Result<RunConfig, ConfigLoadError> {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let limits = Limits {
            max_nodes: Some(50_000),
            max_time: Some(100.0),
            cost: Some(CostLimits::default()),
        };
        load_config(text, &o, &limits)
    }

    #[test]
    fn each_step_fails_with_its_own_kind_naming_the_field() {
        let cfg = load(
            r#"{"nodes": 3000}"#,
            &["seed=4", "loading.pressure_ratio=0.5"],
        )
        .unwrap();
        assert_eq!((cfg.nodes, cfg.seed), (3000, 4));
        assert_eq!(cfg.loading, sim_core::Loading::pressure(0.5));
        let kind = |r: Result<RunConfig, ConfigLoadError>| {
            let e = r.unwrap_err();
            let k = match &e {
                ConfigLoadError::Read { .. } => "read",
                ConfigLoadError::Syntax(_) => "syntax",
                ConfigLoadError::Override(_) => "override",
                ConfigLoadError::Shape(_) => "shape",
                ConfigLoadError::Range(_) => "range",
                ConfigLoadError::Limit(_) => "limit",
            };
            (k, e.field().to_string(), e.is_malformed())
        };
        let s = |k: &'static str, f: &str, malformed| (k, f.to_string(), malformed);
        assert_eq!(kind(load("{", &[])), s("syntax", "config", true));
        assert_eq!(kind(load("[]", &[])), s("syntax", "config", true));
        assert_eq!(
            kind(load(r#"{"seed": 1, "seed": 2}"#, &[])),
            s("syntax", "config", true)
        );
        assert_eq!(kind(load("{}", &["nodes"])), s("override", "--set", true));
        assert_eq!(
            kind(load(r#"{"nodez": 1}"#, &[])),
            s("shape", "nodez", true)
        );
        assert_eq!(kind(load("{}", &["nodes=x"])), s("shape", "nodes", true));
        assert_eq!(
            kind(load(r#"{"nodes": 2}"#, &[])),
            s("range", "nodes", false)
        );
        assert_eq!(
            kind(load(r#"{"nodes": 60000}"#, &[])),
            s("limit", "nodes", false)
        );
        assert_eq!(
            kind(load("{}", &["max_time=500"])),
            s("limit", "max_time", false)
        );
        let e = read_config_file(Some(Path::new("/nonexistent/c.json"))).unwrap_err();
        assert!(
            e.to_string().starts_with("--config /nonexistent/c.json: "),
            "{e}"
        );
        assert!(body_text(b"\xff")
            .unwrap_err()
            .to_string()
            .starts_with("config: not UTF-8"));
    }
}
