//! The product's default run, kept apart by name from the library's [`RunConfig::default`]:
//! the crack-forming model near its critical point (configs/paper-impact.json), what the CLI's
//! `run`, the API and the page start from. The library's default stays the paper's original
//! springs (configs/springs.json), so that no physics test built on `..RunConfig::default()`
//! changes meaning.

use super::errors::{err, ConfigError};
use super::run::RunConfig;
use serde_json::Value;

/// configs/paper-impact.json: beams, triangle cross-sections, damped, E0/E* = 0.2.
pub const PRODUCT_DEFAULT_JSON: &str = include_str!("../../../configs/paper-impact.json");

impl RunConfig {
    /// The product's default run ([`PRODUCT_DEFAULT_JSON`]); not [`Default`], the library's.
    pub fn product_default() -> RunConfig {
        RunConfig::from_json(PRODUCT_DEFAULT_JSON).expect("configs/paper-impact.json is valid")
    }
}

/// Fills the top-level fields a config value leaves out with the product's defaults; a field
/// it gives (`loading` as a whole included) is kept as it is. Not an object: an error naming
/// `config`.
pub fn with_product_defaults(value: &mut Value) -> Result<(), ConfigError> {
    let product: Value = serde_json::from_str(PRODUCT_DEFAULT_JSON).expect("valid JSON");
    let Some(obj) = value.as_object_mut() else {
        return Err(err("config", "must be a JSON object".into()));
    };
    for (name, default) in product.as_object().expect("an object") {
        obj.entry(name.clone()).or_insert_with(|| default.clone());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_product_default_is_the_crack_forming_model_and_the_library_default_the_springs() {
        use crate::config::loading::Loading;
        use crate::config::material::{BondModel, CrossSection};
        let product = RunConfig::product_default();
        assert_eq!(product.bond_model, BondModel::Beam);
        assert_eq!(product.cross_section, CrossSection::Triangles);
        assert_eq!(product.loading, Loading::impact(0.2));
        let mut empty = serde_json::json!({});
        with_product_defaults(&mut empty).unwrap();
        assert_eq!(RunConfig::from_value(empty).unwrap(), product);
        // configs/springs.json names every field the product default sets, so that it gives
        // the library's default whichever base it is read on.
        let springs = include_str!("../../../configs/springs.json");
        assert_eq!(RunConfig::from_json(springs).unwrap(), RunConfig::default());
        let mut on_product: Value = serde_json::from_str(springs).unwrap();
        with_product_defaults(&mut on_product).unwrap();
        assert_eq!(
            RunConfig::from_value(on_product).unwrap(),
            RunConfig::default()
        );
    }

    #[test]
    fn given_fields_are_kept_whole() {
        let mut v = serde_json::json!({"nodes": 500, "loading": {"kind": "pressure", "pressure_ratio": 0.5}});
        with_product_defaults(&mut v).unwrap();
        let cfg = RunConfig::from_value(v).unwrap();
        assert_eq!(cfg.nodes, 500);
        assert_eq!(cfg.loading, crate::config::loading::Loading::pressure(0.5));
        assert_eq!(cfg.thickness, 0.02);
        let e = with_product_defaults(&mut serde_json::json!([1])).unwrap_err();
        assert_eq!(e.field, "config");
    }
}
