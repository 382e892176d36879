//! Property: a config with one field made bad is refused, never accepted and never a panic,
//! and the error is short and names what is wrong. The fields and their types, ranges and
//! choices come from the config's one declaration (the JSON Schema that `GET /api/schema`
//! serves), so a field added later is covered without touching this test. Each field gets a
//! wrong type, a value out of its range (the bound itself where it is exclusive), NaN/Infinity
//! or a number too large for f64 (not JSON: refused as text), a huge string and deep nesting.

use proptest::prelude::*;
use serde_json::{json, Value};
use shellfrag_files::config::{body_text, load_product_config, Limits};

/// Cases per property, each a field made bad (cases that would not be bad, a value of the
/// right type or a bound the field does not have, are drawn again); a few seconds.
const CASES: u32 = 3000;
/// Longest error message accepted: an error must not echo a megabyte of input back.
const MAX_MESSAGE: usize = 400;

/// A field of the config as declared: its path and the schema of its value.
#[derive(Clone, Debug)]
struct Field {
    /// `radius`, or `loading.energy_ratio` for a field of a loading kind.
    path: String,
    /// The loading kind the field belongs to, if any.
    kind: Option<String>,
    schema: Value,
}

/// Every leaf field of the schema: the top-level ones and each loading kind's.
fn fields() -> Vec<Field> {
    let schema = sim_core::config::schema();
    let mut out = Vec::new();
    for (name, s) in schema["properties"].as_object().expect("properties") {
        let variants = s["oneOf"].as_array().cloned().unwrap_or_default();
        let objects: Vec<&Value> = variants.iter().filter(|v| v["type"] == "object").collect();
        if objects.is_empty() {
            out.push(Field {
                path: name.clone(),
                kind: None,
                schema: s.clone(),
            });
            continue;
        }
        for v in objects {
            let kind = v["properties"]["kind"]["const"]
                .as_str()
                .expect("kind")
                .to_string();
            for (f, fs) in v["properties"].as_object().expect("variant properties") {
                if f != "kind" {
                    let path = format!("{name}.{f}");
                    out.push(Field {
                        path,
                        kind: Some(kind.clone()),
                        schema: fs.clone(),
                    });
                }
            }
        }
    }
    assert!(out.len() > 30, "the schema has only {} fields", out.len());
    out
}

fn types(s: &Value) -> Vec<String> {
    match &s["type"] {
        Value::String(t) => vec![t.clone()],
        Value::Array(a) => a
            .iter()
            .filter_map(|t| t.as_str().map(String::from))
            .collect(),
        _ if s["oneOf"].is_array() => vec!["string".into()], // a choice of names
        _ => Vec::new(),
    }
}

/// What is put into the field.
#[derive(Clone, Debug)]
enum Bad {
    /// A JSON value of a type the field does not take.
    WrongType(Value),
    /// A number below the minimum (or at an exclusive one) or above the maximum: `which`
    /// picks the side, `by` how far.
    OutOfRange { above: bool, by: f64 },
    /// A token JSON does not have, or a number too large for f64.
    NotJson(&'static str),
    /// A string of this many characters.
    Huge(usize),
    /// This many nested arrays.
    Nested(usize),
}

fn bad() -> impl Strategy<Value = Bad> {
    let wrong = prop_oneof![
        Just(json!("not a number")),
        Just(json!(true)),
        Just(json!([1, 2])),
        Just(json!({"a": 1})),
        Just(Value::Null),
        Just(json!(3.5)),
        Just(json!(-5)),
        Just(json!(1e30)),
        Just(json!(0)),
        any::<i64>().prop_map(|i| json!(i)),
    ];
    prop_oneof![
        3 => wrong.prop_map(Bad::WrongType),
        3 => (any::<bool>(), prop_oneof![Just(0.0), 1e-9..1e3f64, 1e3..1e300f64])
            .prop_map(|(above, by)| Bad::OutOfRange { above, by }),
        1 => prop::sample::select(vec!["NaN", "Infinity", "-Infinity", "1e999", "-1e400", "nan"])
            .prop_map(Bad::NotJson),
        1 => (100_000usize..2_000_000).prop_map(Bad::Huge),
        1 => (100usize..50_000).prop_map(Bad::Nested),
    ]
}

/// Whether `v` is a value the field accepts by type (the only way a "wrong type" is not one).
fn fits_type(field: &Field, v: &Value) -> bool {
    let t = types(&field.schema);
    let has = |name: &str| t.iter().any(|x| x == name);
    match v {
        Value::Null => has("null"),
        Value::Bool(_) => has("boolean"),
        Value::String(s) => has("string") && choices(field).is_none_or(|c| c.contains(s)),
        Value::Number(n) => has("number") || (has("integer") && (n.is_u64() || n.is_i64())),
        _ => false,
    }
}

fn choices(field: &Field) -> Option<Vec<String>> {
    let v = field.schema["oneOf"].as_array()?;
    Some(
        v.iter()
            .filter_map(|c| c["const"].as_str().map(String::from))
            .collect(),
    )
}

/// The config text with the field set to the placeholder `"@BAD@"`; the kind of a loading
/// field is set too.
fn template(field: &Field) -> String {
    let mut cfg = json!({"nodes": 50});
    let (top, leaf) = field.path.split_once('.').unwrap_or((&field.path, ""));
    if let Some(kind) = &field.kind {
        cfg[top] = json!({"kind": kind, leaf: "@BAD@"});
    } else {
        cfg[top] = json!("@BAD@");
    }
    cfg.to_string()
}

/// The out-of-range number for the field, if it has a bound on that side (else `None`).
fn out_of_range(s: &Value, above: bool, by: f64) -> Option<f64> {
    let bound = |k: &str| s[k].as_f64();
    let x = match above {
        true => match (bound("exclusiveMaximum"), bound("maximum")) {
            (Some(m), _) => m + by,
            (None, Some(m)) => m + by.max(m.abs() * 1e-9).max(1e-300),
            _ => return None,
        },
        false => match (bound("exclusiveMinimum"), bound("minimum")) {
            (Some(m), _) => m - by,
            (None, Some(m)) => m - by.max(m.abs() * 1e-9).max(1e-300),
            _ => return None,
        },
    };
    x.is_finite().then_some(x)
}

/// What the property checks of one case: the error, never an accepted config.
fn check(field: &Field, bad: &Bad) -> Result<(), TestCaseError> {
    let text = template(field);
    let (value_text, expect_field, malformed) = match bad {
        Bad::WrongType(v) if fits_type(field, v) => return Err(TestCaseError::reject("fits")),
        Bad::WrongType(v) => (v.to_string(), field.path.clone(), true),
        Bad::OutOfRange { above, by } => match out_of_range(&field.schema, *above, *by) {
            None => return Err(TestCaseError::reject("no bound on that side")),
            // An integer field gets an integer; one below 0 does not fit its type.
            Some(x) if types(&field.schema).iter().any(|t| t == "integer") => {
                let i = if *above { x.ceil() } else { x.floor() };
                if i.abs() > 9e15 {
                    return Err(TestCaseError::reject("not an exact integer"));
                }
                (format!("{}", i as i64), field.path.clone(), i < 0.0)
            }
            Some(x) => (json!(x).to_string(), field.path.clone(), false),
        },
        Bad::NotJson(t) => (t.to_string(), "config".into(), true),
        Bad::Huge(n) => (json!("x".repeat(*n)).to_string(), field.path.clone(), true),
        Bad::Nested(d) => ("[".repeat(*d) + &"]".repeat(*d), "config".into(), true),
    };
    let text = text.replace("\"@BAD@\"", &value_text);
    let limits = Limits::default();
    let got = body_text(text.as_bytes()).and_then(|t| load_product_config(t, &[], &limits));
    let e = match got {
        Ok(_) => {
            return Err(TestCaseError::fail(format!(
                "accepted {} = {:.80}",
                field.path, value_text
            )))
        }
        Err(e) => e,
    };
    prop_assert!(
        e.message().len() <= MAX_MESSAGE,
        "{}: {} chars: {:.200}",
        field.path,
        e.message().len(),
        e.message()
    );
    prop_assert_eq!(
        e.is_malformed(),
        malformed,
        "{} = {:.80}: {}",
        field.path,
        value_text,
        e.message()
    );
    // A loading's fields are one tagged enum to serde, which names the loading as a whole
    // for a wrong type inside it; a value out of range is named exactly.
    // Nesting deeper than the parser's limit (128) is refused as text, shallower as a type.
    let nested = matches!(bad, Bad::Nested(_)) && e.field() == field.path;
    let named = e.field() == expect_field
        || nested
        || (field.kind.is_some()
            && malformed
            && expect_field != "config"
            && e.field() == "loading");
    prop_assert!(
        named,
        "{} = {:.80}: field {}: {}",
        field.path,
        value_text,
        e.field(),
        e.message()
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: CASES, max_global_rejects: 20 * CASES, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn one_bad_field_is_refused_with_a_short_error_naming_it(
        field in prop::sample::select(fields()),
        bad in bad(),
    ) {
        check(&field, &bad)?;
    }
}

#[test]
fn every_field_of_the_declaration_is_reached() {
    let f = fields();
    for p in [
        "nodes",
        "radius",
        "record",
        "bond_model",
        "loading.energy_ratio",
        "loading.pressure_ratio",
    ] {
        assert!(
            f.iter().any(|x| x.path == p),
            "{p} missing from {:?}",
            f.iter().map(|x| &x.path).collect::<Vec<_>>()
        );
    }
}
