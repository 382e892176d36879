//! Reading a config: serde's shape checks with the failing field's path, then every field's
//! declared range and the rules that tie fields together.

use super::errors::{err, format_number, ConfigError};
use super::loading::Loading;
use super::material::{BendingRule, BondModel};
use super::run::{Integrator, RunConfig};
use super::schema;

/// Bounds of young / density: beyond them the wave speed, the natural time unit R/c and the
/// time step overflow or underflow (a zero step would never reach `max_time`).
const MIN_STIFFNESS_RATIO: f64 = 1e-100;
const MAX_STIFFNESS_RATIO: f64 = 1e100;

/// A serde error with the path of the field it happened at ("config" for the top level).
fn path_error(e: serde_path_to_error::Error<serde_json::Error>) -> ConfigError {
    let path = e.path().to_string();
    let field = if path == "." {
        "config".to_string()
    } else {
        path
    };
    err(&field, e.inner().to_string())
}

impl RunConfig {
    /// Parses JSON text, naming the offending field on failure.
    pub fn from_json(text: &str) -> Result<RunConfig, ConfigError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let cfg: RunConfig = serde_path_to_error::deserialize(de).map_err(path_error)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Parses a JSON value (for example after `--set` overrides), naming the field on failure.
    pub fn from_value(value: serde_json::Value) -> Result<RunConfig, ConfigError> {
        let cfg: RunConfig = serde_path_to_error::deserialize(value).map_err(path_error)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Range checks of every field: each field's declared range (the schema's), then the
    /// rules that tie fields together.
    pub fn validate(&self) -> Result<(), ConfigError> {
        schema::check_ranges(&serde_json::to_value(self).expect("a RunConfig serializes"))?;
        let ratio = self.young / self.density;
        if !(MIN_STIFFNESS_RATIO..=MAX_STIFFNESS_RATIO).contains(&ratio) {
            return Err(err(
                "density",
                format!(
                    "young / density must be in [{}, {}] (the wave speed and the time step follow from it), got {}",
                    format_number(MIN_STIFFNESS_RATIO),
                    format_number(MAX_STIFFNESS_RATIO),
                    format_number(ratio)
                ),
            ));
        }
        if self.fragment_damping > 0.0 && self.integrator == Integrator::Gear {
            return Err(err(
                "fragment_damping",
                "needs integrator \"velocity_verlet\" (it acts between kick-drift steps)".into(),
            ));
        }
        if self.fragment_damping_after_contact.is_some()
            && !matches!(self.loading, Loading::Plate { .. })
        {
            return Err(err(
                "fragment_damping_after_contact",
                "needs loading kind \"plate\" (no other load has a contact to wait for); null: off"
                    .into(),
            ));
        }
        if self.bending_threshold_rule == BendingRule::SurfaceStrain {
            if self.bond_model != BondModel::Beam {
                return Err(err(
                    "bending_threshold_rule",
                    "\"surface_strain\" needs bond_model \"beam\" (a spring does not bend)".into(),
                ));
            }
            if self.bending_threshold.is_some() {
                return Err(err(
                    "bending_threshold",
                    "must be null with bending_threshold_rule \"surface_strain\" (theta_th = eps_th l / h per bond)".into(),
                ));
            }
        }
        if self.bond_model == BondModel::Beam && self.integrator == Integrator::Gear {
            return Err(err(
                "integrator",
                "\"gear\" integrates bond_model \"spring\" only; beams use \"velocity_verlet\""
                    .into(),
            ));
        }
        self.loading.validate()
    }
}
