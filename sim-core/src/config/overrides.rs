//! `--set key=value` overrides of a JSON configuration.

use super::errors::{err, ConfigError};

/// Applies a `key=value` override (dotted key, JSON value or a bare string) to a JSON config.
pub fn apply_override(config: &mut serde_json::Value, assignment: &str) -> Result<(), ConfigError> {
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| err("--set", format!("expected key=value, got `{assignment}`")))?;
    let value: serde_json::Value =
        serde_json::from_str(raw).unwrap_or_else(|_| serde_json::Value::String(raw.to_string()));
    let mut node = config;
    let parts: Vec<&str> = key.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        if !node.is_object() {
            return Err(err(key, "cannot set a field inside a non-object".into()));
        }
        let obj = node.as_object_mut().expect("checked to be an object");
        if i + 1 == parts.len() {
            obj.insert(part.to_string(), value);
            return Ok(());
        }
        let leaf = parts[parts.len() - 1];
        node = obj.entry(part.to_string()).or_insert_with(|| {
            // A missing `loading` object gets the kind whose declaration has the field.
            let mut m = serde_json::Map::new();
            if *part == "loading" {
                if let Some(k) = super::schema::kind_of_loading_field(leaf) {
                    m.insert("kind".into(), serde_json::Value::String(k.into()));
                }
            }
            serde_json::Value::Object(m)
        });
    }
    Ok(())
}
