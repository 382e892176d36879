//! The study file: the model variants, each a set of config fields over a common base, and
//! the loads each is swept at.

use crate::error::StudyError;
use serde::Deserialize;
use shellfrag_files::config::{load_config, Limits};
use sim_core::RunConfig;

/// The study file (JSON, see docs/model-variants.md).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantFile {
    /// Config fields every variant starts from (a run config object).
    #[serde(default)]
    pub base: serde_json::Map<String, serde_json::Value>,
    /// Node count of every run.
    pub nodes: usize,
    /// Realizations (seeds seed0 ..) per load.
    pub realizations: u64,
    #[serde(default = "one")]
    pub seed0: u64,
    pub variants: Vec<Variant>,
}

fn one() -> u64 {
    1
}

/// One model variant.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Short name (file names and the report's rows): letters, digits, `-`, `_`.
    pub name: String,
    /// What the variant is, in a few words.
    pub about: String,
    /// The config fields it sets over the base.
    #[serde(default)]
    pub set: serde_json::Map<String, serde_json::Value>,
    /// Impact loads E0/E* (empty: no impact sweep).
    #[serde(default)]
    pub impact: Vec<f64>,
    /// Pressure loads P0/P* (empty: no pressure sweep).
    #[serde(default)]
    pub pressure: Vec<f64>,
}

impl VariantFile {
    /// Reads and checks a study file.
    pub fn parse(text: &str) -> Result<VariantFile, StudyError> {
        let f: VariantFile = serde_json::from_str(text)
            .map_err(|e| StudyError::Input(format!("variant study file: {e}")))?;
        f.check()?;
        Ok(f)
    }

    /// Checks names, loads and every variant's config.
    pub fn check(&self) -> Result<(), StudyError> {
        let f = self;
        if f.realizations == 0 {
            return Err(StudyError::Input("realizations: must be >= 1".into()));
        }
        let mut names = std::collections::HashSet::new();
        for v in &f.variants {
            let ok = !v.name.is_empty()
                && v.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
            if !ok || !names.insert(v.name.as_str()) {
                return Err(StudyError::Input(format!(
                    "variants: name `{}` must be unique, non-empty, of letters, digits, - and _",
                    v.name
                )));
            }
            let bad = v
                .impact
                .iter()
                .chain(&v.pressure)
                .find(|l| !l.is_finite() || **l <= 0.0);
            if let Some(l) = bad {
                return Err(StudyError::Input(format!(
                    "variants[{}]: loads must be > 0, got {l}",
                    v.name
                )));
            }
            f.config(v)?;
        }
        Ok(())
    }

    /// The base config of a variant: base fields, then the variant's, then `nodes`.
    pub fn config(&self, v: &Variant) -> Result<RunConfig, StudyError> {
        let mut merged = self.base.clone();
        merged.extend(v.set.clone());
        merged.insert("nodes".into(), self.nodes.into());
        let text = serde_json::Value::Object(merged).to_string();
        load_config(&text, &[], &Limits::default())
            .map_err(|e| StudyError::Input(format!("variants[{}]: {e}", v.name)))
    }
}
