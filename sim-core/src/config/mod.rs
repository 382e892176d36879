//! The run configuration: every field declared once ([`run`]: meaning, type, default, range,
//! unit), and what is derived from the declaration: the validation with field-named errors, the
//! `--set` overrides, the JSON Schema and docs/config.md.
//!
//! Parsing is `serde` with `deny_unknown_fields`; [`RunConfig::validate`] then checks ranges and
//! returns an error that names the field and the allowed range.

mod defaults;
mod doc;
mod errors;
mod loading;
mod material;
mod overrides;
mod run;
mod schema;
mod units;
mod validate;

pub use defaults::{with_product_defaults, PRODUCT_DEFAULT_JSON};
pub use doc::config_doc;
pub(crate) use errors::err;
pub use errors::{format_number, ConfigError};
pub use loading::{Loading, PressureSplit};
pub use material::{BendingRule, BondModel, CrossSection, ThresholdDistribution};
pub use overrides::apply_override;
pub use run::{Integrator, RunConfig, MAX_NODES};
pub use schema::{declared_schema, field_order, kind_of_loading_field, schema, Range};
pub use units::NaturalUnits;
