//! The sweep record `FILE.sweep.json` beside a sweep CSV: the program version, the model
//! version of its numbers ([`sim_core::MODEL_VERSION`]) and the settings every run of the
//! sweep shares (the swept kind, `raw`, and the full resolved run config without the seed and
//! the swept load value, which change from row to row). Resuming
//! compares it with the new invocation's, merging compares the records of the inputs: settings
//! that differ are refused by name, so rows made with another damping (say) are never skipped
//! as "already done" nor pooled into one dataset.

use crate::loads::LoadKind;
use serde_json::Value;
use shellfrag_files::output::write_atomic;
use sim_core::{RunConfig, MODEL_VERSION};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Version of the record's own layout.
const FORMAT: u64 = 1;

/// The program that wrote a sweep: the crate version, plus the build id given at build time in
/// the environment variable `SHELLFRAG_GIT_DESCRIBE` (e.g. the output of `git describe
/// --always --dirty`), if any.
pub fn program_version() -> String {
    let version = concat!("shellfrag ", env!("CARGO_PKG_VERSION"));
    match option_env!("SHELLFRAG_GIT_DESCRIBE") {
        Some(id) if !id.is_empty() => format!("{version} ({id})"),
        _ => version.to_string(),
    }
}

/// The record file of a sweep CSV: `FILE.sweep.json` for `FILE.csv`.
pub fn record_path(csv: &Path) -> PathBuf {
    companion_path(csv, "sweep.json")
}

/// The file beside a sweep CSV `FILE.csv` named `FILE.{suffix}`.
pub fn companion_path(csv: &Path, suffix: &str) -> PathBuf {
    let name = csv
        .file_name()
        .and_then(|s| s.to_str())
        .unwrap_or("sweep.csv");
    let stem = name.strip_suffix(".csv").unwrap_or(name);
    csv.with_file_name(format!("{stem}.{suffix}"))
}

/// What a sweep's rows share.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRecord {
    pub program: String,
    /// The model version of the rows' numbers; a record from before versions has none and
    /// matches no build.
    pub model_version: Option<u32>,
    /// The swept load's name ([`LoadKind::name`]).
    pub kind: String,
    /// The loads are raw (m/s, Pa) rather than natural units.
    pub raw: bool,
    /// The run config as the runs get it, without `seed` and the swept load fields.
    pub base: Value,
}

/// One setting that differs between two records: its name and both values (JSON text;
/// "(absent)" where a record lacks it).
#[derive(Clone, Debug, PartialEq)]
pub struct Difference {
    pub field: String,
    pub first: String,
    pub second: String,
}

/// The differences as `field: A vs B; ...`.
pub fn describe(diffs: &[Difference], first: &str, second: &str) -> String {
    diffs
        .iter()
        .map(|d| {
            format!(
                "{}: {} ({first}) vs {} ({second})",
                d.field, d.first, d.second
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

impl SweepRecord {
    /// The record of a sweep of `kind` whose runs are `config` with the seed and the load
    /// replaced.
    pub fn new(kind: LoadKind, raw: bool, config: &RunConfig) -> SweepRecord {
        SweepRecord {
            program: program_version(),
            model_version: Some(MODEL_VERSION),
            kind: kind.name().to_string(),
            raw,
            base: shared_settings(kind, config),
        }
    }

    pub fn to_json(&self) -> String {
        let v = serde_json::json!({
            "format": FORMAT,
            "program": self.program,
            "model_version": self.model_version,
            "kind": self.kind,
            "raw": self.raw,
            "base": self.base,
        });
        serde_json::to_string_pretty(&v).expect("JSON") + "\n"
    }

    pub fn parse(text: &str) -> Result<SweepRecord, String> {
        let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
        let field = |name: &str| v.get(name).ok_or_else(|| format!("no field `{name}`"));
        let text_of = |name: &str| -> Result<String, String> {
            field(name)?
                .as_str()
                .map(String::from)
                .ok_or_else(|| format!("`{name}` must be a string"))
        };
        let model_version = match v.get("model_version") {
            None | Some(Value::Null) => None,
            Some(x) => Some(
                x.as_u64()
                    .and_then(|n| u32::try_from(n).ok())
                    .ok_or("`model_version` must be a whole number")?,
            ),
        };
        let kind = text_of("kind")?;
        Ok(SweepRecord {
            program: text_of("program")?,
            model_version,
            raw: field("raw")?
                .as_bool()
                .ok_or("`raw` must be true or false")?,
            base: with_defaults(&kind, field("base")?),
            kind,
        })
    }

    /// The record beside `csv`, `None` if there is none (a sweep written before records).
    pub fn read(csv: &Path) -> Result<Option<SweepRecord>, String> {
        let path = record_path(csv);
        match std::fs::read_to_string(&path) {
            Ok(text) => SweepRecord::parse(&text)
                .map(Some)
                .map_err(|e| format!("{}: {e}", path.display())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(format!("{}: {e}", path.display())),
        }
    }

    /// Writes the record beside `csv` (atomically).
    pub fn write(&self, csv: &Path) -> Result<(), String> {
        let path = record_path(csv);
        write_atomic(&path, self.to_json().as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The settings that differ, by dotted name (`damping`, `loading.vent`, `kind`,
    /// `model_version`: rows of two model versions are two datasets), leaving out those named
    /// in `ignore` (the program version is never a setting).
    pub fn differences(&self, other: &SweepRecord, ignore: &[&str]) -> Vec<Difference> {
        let settings = |r: &SweepRecord| {
            let mut out = BTreeMap::new();
            out.insert("kind".to_string(), Value::from(r.kind.clone()).to_string());
            out.insert("raw".to_string(), r.raw.to_string());
            let version = r
                .model_version
                .map_or("(none)".to_string(), |v| v.to_string());
            out.insert("model_version".to_string(), version);
            leaves("", &r.base, &mut out);
            out
        };
        let (a, b) = (settings(self), settings(other));
        let absent = "(absent)".to_string();
        let mut names: Vec<&String> = a.keys().chain(b.keys()).collect();
        names.sort();
        names.dedup();
        names
            .into_iter()
            .filter(|n| !ignore.contains(&n.as_str()))
            .filter_map(|n| {
                let (x, y) = (a.get(n).unwrap_or(&absent), b.get(n).unwrap_or(&absent));
                (x != y).then(|| Difference {
                    field: n.clone(),
                    first: x.clone(),
                    second: y.clone(),
                })
            })
            .collect()
    }
}

/// The settings of `config` that every run of a sweep of `kind` shares: the config as JSON
/// without the seed and the swept load fields.
fn shared_settings(kind: LoadKind, config: &RunConfig) -> Value {
    let mut base = serde_json::to_value(config).expect("a RunConfig serializes");
    if let Some(map) = base.as_object_mut() {
        map.remove("seed");
        if let Some(loading) = map.get_mut("loading").and_then(Value::as_object_mut) {
            for field in kind.swept_fields() {
                loading.remove(*field);
            }
        }
    }
    base
}

/// A stored record's settings with the fields its program did not have yet filled in with
/// their defaults, as this build writes them. A field added to the config defaults to the
/// behaviour from before it (the model version says when numbers change), so a sweep written
/// before the field existed resumes and merges as the same settings. A record this build
/// cannot read as a config (an unknown kind, a field it no longer has) is kept as written
/// and so differs by name.
fn with_defaults(kind: &str, base: &Value) -> Value {
    let Ok(kind) = kind.parse::<LoadKind>() else {
        return base.clone();
    };
    match serde_json::from_value::<RunConfig>(base.clone()) {
        Ok(config) => shared_settings(kind, &config),
        Err(_) => base.clone(),
    }
}

/// The leaves of a JSON value by dotted path, as JSON text.
fn leaves(prefix: &str, v: &Value, out: &mut BTreeMap<String, String>) {
    match v {
        Value::Object(map) if !map.is_empty() => {
            for (k, child) in map {
                let path = match prefix {
                    "" => k.clone(),
                    _ => format!("{prefix}.{k}"),
                };
                leaves(&path, child, out);
            }
        }
        _ => {
            out.insert(prefix.to_string(), v.to_string());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(kind: LoadKind, cfg: RunConfig) -> SweepRecord {
        SweepRecord::new(kind, false, &cfg)
    }

    #[test]
    fn the_swept_load_and_the_seed_are_not_settings() {
        let a = record(LoadKind::Impact, RunConfig::default());
        let b = record(
            LoadKind::Impact,
            RunConfig {
                seed: 99,
                loading: sim_core::Loading::impact(3.0),
                ..RunConfig::default()
            },
        );
        assert_eq!(a.differences(&b, &[]), vec![]);
        assert!(a.base.get("seed").is_none());
        let back = SweepRecord::parse(&a.to_json()).unwrap();
        assert_eq!(back, a);
    }

    #[test]
    fn differences_name_the_field_and_both_values() {
        let a = record(LoadKind::Impact, RunConfig::default());
        let b = record(
            LoadKind::Impact,
            RunConfig {
                damping: 0.25,
                nodes: 777,
                ..RunConfig::default()
            },
        );
        let d = a.differences(&b, &["nodes"]);
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].field, "damping");
        assert_eq!(d[0].second, "0.25");
        assert_eq!(
            d[0].first,
            Value::from(RunConfig::default().damping).to_string()
        );
        let text = describe(&d, "a.csv", "b.csv");
        assert!(
            text.starts_with("damping: ") && text.contains("0.25 (b.csv)"),
            "{text}"
        );
        assert_eq!(a.differences(&b, &[]).len(), 2);
        let mut c = a.clone();
        c.kind = "pressure".into();
        assert_eq!(a.differences(&c, &[])[0].field, "kind");
    }

    #[test]
    fn rows_of_two_model_versions_are_two_datasets() {
        let a = record(LoadKind::Impact, RunConfig::default());
        assert_eq!(a.model_version, Some(MODEL_VERSION));
        let mut older = a.clone();
        older.model_version = Some(MODEL_VERSION + 1);
        let d = a.differences(&older, &[]);
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].field, "model_version");
        // A record from before versions matches no build.
        let text = a
            .to_json()
            .replace(&format!("\"model_version\": {MODEL_VERSION},"), "");
        let unversioned = SweepRecord::parse(&text).unwrap();
        assert_eq!(unversioned.model_version, None);
        assert_eq!(a.differences(&unversioned, &[])[0].second, "(none)");
        let bad = a.to_json().replace(
            &format!("\"model_version\": {MODEL_VERSION}"),
            "\"model_version\": -1",
        );
        assert!(SweepRecord::parse(&bad)
            .unwrap_err()
            .contains("model_version"));
    }

    #[test]
    fn a_record_from_before_a_field_existed_has_that_fields_default() {
        let now = record(LoadKind::Impact, RunConfig::default());
        let mut older: Value = serde_json::from_str(&now.to_json()).unwrap();
        let base = older["base"].as_object_mut().unwrap();
        assert!(base.remove("bending_threshold_rule").is_some());
        let text = older.to_string();
        assert_eq!(
            SweepRecord::parse(&text).unwrap().differences(&now, &[]),
            vec![]
        );
        // A value that is not the default still differs.
        let changed = text.replace("\"damping\":0.0,", "\"damping\":0.07,");
        assert_ne!(changed, text);
        let d = SweepRecord::parse(&changed).unwrap().differences(&now, &[]);
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].field, "damping");
        // A field this build does not know is kept and named.
        let unknown = text.replace("\"damping\":", "\"retired_setting\":1,\"damping\":");
        let d = SweepRecord::parse(&unknown).unwrap().differences(&now, &[]);
        assert!(
            d.iter()
                .any(|d| d.field == "retired_setting" && d.second == "(absent)"),
            "{d:?}"
        );
    }

    #[test]
    fn a_record_that_is_not_one_is_refused_by_field() {
        assert!(SweepRecord::parse("{").unwrap_err().starts_with("not JSON"));
        let e = SweepRecord::parse(r#"{"program": "x", "kind": "impact", "base": {}}"#);
        assert_eq!(e.unwrap_err(), "no field `raw`");
        assert_eq!(
            record_path(Path::new("/d/impact.csv")),
            PathBuf::from("/d/impact.sweep.json")
        );
    }
}
