//! The JSON Schema of [`RunConfig`], derived by schemars from the declaration (the struct's doc
//! comments, serde attributes and `schemars(extend(..))` ranges), and what is read from it: the
//! ranges [`RunConfig::validate`] checks, the loading kind a `--set` key implies, the schema
//! the server serves with the product's defaults.

use super::errors::{err, format_number, ConfigError};
use super::run::RunConfig;
use serde::de::{Deserializer, IgnoredAny, MapAccess, Visitor};
use serde_json::Value;
use std::sync::OnceLock;

/// The schema of the declaration, subschemas inlined (one self-contained object per field),
/// with the library's defaults ([`RunConfig::default`]).
pub fn declared_schema() -> &'static Value {
    static SCHEMA: OnceLock<Value> = OnceLock::new();
    SCHEMA.get_or_init(|| {
        let generator = schemars::generate::SchemaSettings::draft2020_12()
            .with(|s| s.inline_subschemas = true)
            .into_generator();
        generator.into_root_schema_for::<RunConfig>().to_value()
    })
}

/// The top-level fields in the order they are declared (a JSON object's keys come back sorted,
/// the serialized struct keeps the declaration's order).
pub fn field_order() -> &'static [String] {
    static ORDER: OnceLock<Vec<String>> = OnceLock::new();
    ORDER.get_or_init(|| {
        let text = serde_json::to_string(&RunConfig::default()).expect("a RunConfig serializes");
        let mut de = serde_json::Deserializer::from_str(&text);
        de.deserialize_map(KeysInOrder)
            .expect("a serialized RunConfig is an object")
    })
}

/// Collects the keys of a JSON object in the order of the text.
struct KeysInOrder;

impl<'de> Visitor<'de> for KeysInOrder {
    type Value = Vec<String>;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("an object")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Vec<String>, A::Error> {
        let mut keys = Vec::new();
        while let Some((k, IgnoredAny)) = map.next_entry::<String, IgnoredAny>()? {
            keys.push(k);
        }
        Ok(keys)
    }
}

/// The schema a client is served: the declaration with the product's defaults
/// ([`RunConfig::product_default`], what a run gets for the fields it leaves out) and the
/// fields' declaration order (`x-order`, as JSON objects carry none).
pub fn schema() -> Value {
    let mut schema = declared_schema().clone();
    let product = serde_json::to_value(RunConfig::product_default()).expect("serializes");
    if let Some(props) = schema["properties"].as_object_mut() {
        for (name, prop) in props.iter_mut() {
            if let Some(v) = product.get(name) {
                prop["default"] = v.clone();
            }
        }
    }
    schema["x-order"] = field_order().iter().cloned().collect();
    schema
}

/// The variants of the `loading` field: one object schema per kind.
pub fn loading_variants() -> &'static [Value] {
    declared_schema()["properties"]["loading"]["oneOf"]
        .as_array()
        .map(Vec::as_slice)
        .unwrap_or(&[])
}

/// The kind (`impact`, `pressure`, `plate`) a variant's schema stands for.
pub fn variant_kind(variant: &Value) -> Option<&str> {
    variant["properties"]["kind"]["const"].as_str()
}

/// The first loading kind that has the field `name` (`velocity` and `energy_ratio` imply
/// impact, the first declared).
pub fn kind_of_loading_field(name: &str) -> Option<&'static str> {
    loading_variants()
        .iter()
        .filter(|v| name != "kind" && v["properties"].get(name).is_some())
        .find_map(variant_kind)
}

/// Checks every field of `value` (a serialized config) against the range its schema declares,
/// in declaration order, the chosen loading kind's fields as `loading.X`.
pub(super) fn check_ranges(value: &Value) -> Result<(), ConfigError> {
    let props = &declared_schema()["properties"];
    for name in field_order() {
        let (Some(v), prop) = (value.get(name), &props[name]) else {
            continue;
        };
        match prop["oneOf"].as_array() {
            Some(variants) if v.is_object() => {
                let kind = v["kind"].as_str();
                if let Some(variant) = variants.iter().find(|s| variant_kind(s) == kind) {
                    check_object(&format!("{name}."), v, variant)?;
                }
            }
            _ => check_bounds(name, v, prop)?,
        }
    }
    Ok(())
}

/// The ranges of an object's fields, named `prefix` + field.
fn check_object(prefix: &str, value: &Value, schema: &Value) -> Result<(), ConfigError> {
    let Some(props) = schema["properties"].as_object() else {
        return Ok(());
    };
    for (name, prop) in props {
        if let Some(v) = value.get(name) {
            check_bounds(&format!("{prefix}{name}"), v, prop)?;
        }
    }
    Ok(())
}

/// The declared range of a numeric field: lower bound (value, open) and upper bound.
pub struct Range {
    pub low: Option<(f64, bool)>,
    pub high: Option<(f64, bool)>,
}

impl Range {
    /// The range a field's schema declares, if it declares one.
    pub fn of(schema: &Value) -> Option<Range> {
        let bound =
            |closed: &str, open: &str| match (schema[closed].as_f64(), schema[open].as_f64()) {
                (_, Some(x)) => Some((x, true)),
                (Some(x), None) => Some((x, false)),
                (None, None) => None,
            };
        let range = Range {
            low: bound("minimum", "exclusiveMinimum"),
            high: bound("maximum", "exclusiveMaximum"),
        };
        (range.low.is_some() || range.high.is_some()).then_some(range)
    }

    fn contains(&self, x: f64) -> bool {
        let above = match self.low {
            Some((lo, true)) => x > lo,
            Some((lo, false)) => x >= lo,
            None => true,
        };
        let below = match self.high {
            Some((hi, true)) => x < hi,
            Some((hi, false)) => x <= hi,
            None => true,
        };
        x.is_finite() && above && below
    }
}

/// `[lo, hi]`, `(lo, hi]`, ... as the errors and the docs write a range.
impl std::fmt::Display for Range {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (lb, lo) = match self.low {
            Some((x, open)) => (if open { "(" } else { "[" }, format_number(x)),
            None => ("(", "-inf".into()),
        };
        let (rb, hi) = match self.high {
            Some((x, open)) => (if open { ")" } else { "]" }, format_number(x)),
            None => (")", "inf".into()),
        };
        write!(f, "{lb}{lo}, {hi}{rb}")
    }
}

/// A value against its field's declared range. A number the serializer could not write (NaN,
/// infinity: JSON null) in a field that does not allow null is out of range too.
fn check_bounds(field: &str, value: &Value, schema: &Value) -> Result<(), ConfigError> {
    let Some(range) = Range::of(schema) else {
        return Ok(());
    };
    let x = match value {
        Value::Number(n) => n.as_f64().unwrap_or(f64::NAN),
        Value::Null if !allows_null(schema) => f64::NAN,
        _ => return Ok(()),
    };
    if range.contains(x) {
        Ok(())
    } else {
        Err(err(
            field,
            format!("must be in {range}, got {}", format_number(x)),
        ))
    }
}

fn allows_null(schema: &Value) -> bool {
    match &schema["type"] {
        Value::String(t) => t == "null",
        Value::Array(ts) => ts.iter().any(|t| t == "null"),
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The config with `field` (dotted) set to `value`, checked.
    fn with(field: &str, value: Value) -> Result<(), ConfigError> {
        let mut v = serde_json::to_value(RunConfig::default()).unwrap();
        match field.split_once('.') {
            Some((outer, inner)) => v[outer][inner] = value,
            None => v[field] = value,
        }
        check_ranges(&v)
    }

    #[test]
    fn every_declared_bound_is_checked_and_named() {
        let props = declared_schema()["properties"].as_object().unwrap();
        let mut checked = 0;
        for (name, prop) in props {
            let Some(range) = Range::of(prop) else {
                continue;
            };
            if let Some((lo, open)) = range.low {
                let outside = if open { lo } else { lo - 0.5 };
                let e = with(name, outside.into()).unwrap_err();
                assert_eq!(e.field, *name);
                assert!(e.message.starts_with(&format!("must be in {range}")), "{e}");
                checked += 1;
            }
            if let Some((hi, _)) = range.high {
                assert_eq!(
                    with(name, (hi * 2.0 + 1.0).into()).unwrap_err().field,
                    *name
                );
                checked += 1;
            }
        }
        assert!(checked >= 40, "{checked} bounds");
    }

    #[test]
    fn the_ranges_are_the_declared_ones() {
        let e = with("nodes", 3.into()).unwrap_err();
        assert_eq!(e.to_string(), "nodes: must be in [4, 4000000], got 3");
        let e = with("breaking_strain", 0.into()).unwrap_err();
        assert_eq!(e.to_string(), "breaking_strain: must be in (0, 1], got 0");
        assert!(with("breaking_strain", 1.into()).is_ok());
        assert!(with("bending_threshold", Value::Null).is_ok());
        let e = with("bending_threshold", 1.5.into()).unwrap_err();
        assert_eq!(e.field, "bending_threshold");
        let plate = serde_json::to_value(crate::config::loading::Loading::plate(1.0)).unwrap();
        let mut v = serde_json::to_value(RunConfig::default()).unwrap();
        v["loading"] = plate;
        v["loading"]["contact_stiffness"] = 0.into();
        let e = check_ranges(&v).unwrap_err();
        assert_eq!(
            e.to_string(),
            "loading.contact_stiffness: must be in (0, 100], got 0"
        );
        let e = with("loading.energy_ratio", (-1).into()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "loading.energy_ratio: must be in [0, 100000000], got -1"
        );
    }

    #[test]
    fn a_loading_field_implies_the_kind_that_declares_it() {
        assert_eq!(kind_of_loading_field("energy_ratio"), Some("impact"));
        assert_eq!(kind_of_loading_field("leak_speed"), Some("pressure"));
        assert_eq!(kind_of_loading_field("friction"), Some("plate"));
        assert_eq!(kind_of_loading_field("kind"), None);
        assert_eq!(kind_of_loading_field("nodes"), None);
    }

    #[test]
    fn the_served_schema_has_the_product_defaults_in_declaration_order() {
        let s = schema();
        assert_eq!(s["properties"]["bond_model"]["default"], "beam");
        assert_eq!(s["properties"]["loading"]["default"]["energy_ratio"], 0.2);
        assert_eq!(
            declared_schema()["properties"]["bond_model"]["default"],
            "spring"
        );
        let order: Vec<&str> = s["x-order"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        assert_eq!(&order[..3], ["nodes", "seed", "placement"]);
        assert_eq!(order.last(), Some(&"record_interval"));
    }
}
