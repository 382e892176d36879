//! docs/config.md, written from the declaration's schema: one row per field with its default,
//! range, unit and meaning, one table per loading kind. `shellfrag config-doc` prints it; a
//! test fails when the committed file differs.

use super::run::RunConfig;
use super::schema::{field_order, loading_variants, schema, variant_kind, Range};
use serde_json::Value;
use std::fmt::Write;

const PREAMBLE: &str = "# Run configuration

<!-- Written by `shellfrag config-doc > docs/config.md` from the declaration of the fields
(sim-core/src/config/); edit the declaration, not this file. -->

JSON, unknown fields rejected; every field is optional. A bad config gets a one-line error naming
the field and the allowed range, e.g. `error: breaking_strain: must be in (0, 1], got -1`, and
exit code 2 (HTTP 400 or 422 with `{\"error\", \"field\"}` from the API). The same declaration gives
`GET /api/schema` (a JSON Schema with these defaults, ranges, units and meanings), `--set
key=value` and the page's form; what each quantity does in the model: [model.md](model.md).

The default is the product's default run, the crack-forming model near its critical point
(`configs/paper-impact.json`): what `shellfrag run` without `--config`, a POST /api/runs that
leaves fields out and the page start from. The library default is `RunConfig::default()`, the
paper's original central springs (`configs/springs.json`): what the physics tests and the
studies (sweeps, variants, the reproduction) build on. The springs are not the product's
default because with them an impact shatters into dust (3245 fragments of 5000 nodes at
E0/E* = 1.2): a membrane of springs has no bending stiffness and forms no cracks.

";

const UNITS: &str = "## Units

Raw values are SI (or any consistent system); the defaults are dimensionless (`R = E = rho = 1`).
Natural units, reported in every summary (`natural_units`):

| quantity | definition |
|---|---|
| wave speed | `c = sqrt(E / rho)` |
| transit time | `R / c`; `max_time`, `quiet_time`, `sample_interval`, `record_interval` are given in it |
| ideal burst pressure | `P* = 2 E h eps_c / R` (static membrane strain `P R / (2 E h)` reaches `eps_c`) |
| critical impact velocity | `v* = eps_c sqrt(2 E / rho)`, energy `E* = M v*^2 / 2`, `M = rho h 4 pi R^2` |
| breathing period | `2 pi R sqrt(rho / (2 E))` |
";

/// The whole of docs/config.md.
pub fn config_doc() -> String {
    let served = schema();
    let library = serde_json::to_value(RunConfig::default()).expect("serializes");
    let mut out = String::from(PREAMBLE);
    out.push_str("| field | default | library default | range | unit | meaning |\n");
    out.push_str("|---|---|---|---|---|---|\n");
    for name in field_order() {
        let prop = &served["properties"][name];
        let range = if name == "loading" {
            "one of the kinds below".to_string()
        } else {
            range_text(prop)
        };
        row(
            &mut out,
            &[
                format!("`{name}`"),
                value_text(&prop["default"]),
                value_text(&library[name]),
                range,
                unit_text(prop),
                meaning_text(prop),
            ],
        );
    }
    out.push_str("\n## `loading`\n\n");
    out.push_str("One of the kinds below, chosen by `\"kind\"`; each kind has its own fields.\n");
    for variant in loading_variants() {
        loading_kind(&mut out, variant);
    }
    out.push('\n');
    out.push_str(UNITS);
    out
}

/// A table of one loading kind's fields.
fn loading_kind(out: &mut String, variant: &Value) {
    let kind = variant_kind(variant).unwrap_or("?");
    let about = variant["description"].as_str().unwrap_or("");
    let _ = write!(out, "\n### `\"kind\": \"{kind}\"`\n\n{about}\n\n");
    out.push_str("| field | default | range | unit | meaning |\n|---|---|---|---|---|\n");
    let empty = serde_json::Map::new();
    let props = variant["properties"].as_object().unwrap_or(&empty);
    for (name, prop) in props.iter().filter(|(n, _)| *n != "kind") {
        let default = match prop.get("default") {
            Some(v) => value_text(v),
            None => "null".into(),
        };
        row(
            out,
            &[
                format!("`loading.{name}`"),
                default,
                range_text(prop),
                unit_text(prop),
                meaning_text(prop),
            ],
        );
    }
}

fn row(out: &mut String, cells: &[String]) {
    let cells: Vec<String> = cells.iter().map(|c| c.replace('|', "\\|")).collect();
    let _ = writeln!(out, "| {} |", cells.join(" | "));
}

/// A default as JSON, in code quotes (an absent value is null).
fn value_text(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        v => format!("`{v}`"),
    }
}

/// The allowed values: a range, the choices, or the type.
fn range_text(prop: &Value) -> String {
    if let Some(choices) = choices(prop) {
        return choices
            .iter()
            .map(|(c, _)| format!("`\"{c}\"`"))
            .collect::<Vec<_>>()
            .join(", ");
    }
    let ty = &prop["type"];
    let is = |t: &str| ty == t || ty.as_array().is_some_and(|a| a.iter().any(|x| x == t));
    match Range::of(prop) {
        Some(r) if is("integer") && r.high.is_none() => "any u64".into(),
        Some(r) => short_range(&r),
        None if is("boolean") => "`false`, `true`".into(),
        None => String::new(),
    }
}

/// A range with large bounds as powers of ten (1e9, not 1000000000).
fn short_range(r: &Range) -> String {
    let n = |x: f64| {
        if x.abs() >= 1e5 {
            format!("{x:e}")
        } else {
            format!("{x}")
        }
    };
    let (lb, lo) = r.low.map_or(("(", "-inf".into()), |(x, open)| {
        (if open { "(" } else { "[" }, n(x))
    });
    let (rb, hi) = r.high.map_or((")", "inf".into()), |(x, open)| {
        (if open { ")" } else { "]" }, n(x))
    });
    format!("{lb}{lo}, {hi}{rb}")
}

/// The choices of an enumerated field with what each means.
fn choices(prop: &Value) -> Option<Vec<(String, String)>> {
    if let Some(list) = prop["oneOf"].as_array() {
        let c: Option<Vec<_>> = list
            .iter()
            .map(|v| {
                let name = v["const"].as_str()?.to_string();
                Some((name, v["description"].as_str().unwrap_or("").to_string()))
            })
            .collect();
        return c;
    }
    prop["enum"].as_array().map(|list| {
        list.iter()
            .filter_map(|v| v.as_str().map(|s| (s.to_string(), String::new())))
            .collect()
    })
}

fn unit_text(prop: &Value) -> String {
    prop["x-unit"].as_str().unwrap_or("-").to_string()
}

/// The field's meaning, then what each of its choices means.
fn meaning_text(prop: &Value) -> String {
    let mut text = prop["description"]
        .as_str()
        .unwrap_or("")
        .replace('\n', " ");
    for (name, about) in choices(prop).unwrap_or_default() {
        if !about.is_empty() {
            let _ = write!(text, " `\"{name}\"`: {}", about.replace('\n', " "));
        }
    }
    text
}

#[cfg(test)]
mod tests {
    #[test]
    fn docs_config_md_is_what_the_declaration_writes() {
        let committed = include_str!("../../../docs/config.md");
        assert!(
            committed == super::config_doc(),
            "docs/config.md is stale: regenerate it with \
             `cargo run --release -p shellfrag -- config-doc > docs/config.md`"
        );
    }

    #[test]
    fn every_declared_field_is_in_the_docs() {
        let doc = super::config_doc();
        for name in super::field_order() {
            assert!(doc.contains(&format!("| `{name}` |")), "{name}");
        }
        assert!(
            crate::config::schema::declared_schema()["properties"]["nodes"]["maximum"] == 4_000_000
        );
    }
}
