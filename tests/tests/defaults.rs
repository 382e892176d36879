//! One set of defaults: `GET /api/schema` serves the fields' declaration with the defaults a
//! POST gets for the fields it leaves out, and those are the crack-forming model of
//! configs/paper-impact.json, as `shellfrag run` without `--config` uses.

use serde_json::json;
use shellfrag_e2e::http::{get, request};
use shellfrag_e2e::server::binary;
use shellfrag_e2e::{Server, TempDir};
use std::process::Command;

/// Equal as JSON, numbers by value (15 and 15.0 alike).
fn same(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x == y,
        _ => match (a.as_object(), b.as_object()) {
            (Some(p), Some(q)) => p.len() == q.len() && p.iter().all(|(k, v)| same(v, &q[k])),
            _ => a == b,
        },
    }
}

fn paper_impact() -> serde_json::Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/paper-impact.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn the_schema_serves_the_declaration_with_the_product_defaults() {
    let dir = TempDir::new("schema");
    let s = Server::start(dir.path(), &[]);
    let r = get(s.addr, "/api/schema");
    assert_eq!(r.status, 200, "{}", r.text());
    let schema = r.json();
    let props = &schema["properties"];
    for (name, value) in paper_impact().as_object().unwrap() {
        assert!(
            same(&props[name]["default"], value),
            "{name}: {}",
            props[name]
        );
    }
    assert_eq!(props["nodes"]["minimum"], 4);
    assert_eq!(props["nodes"]["maximum"], 4_000_000);
    assert_eq!(props["breaking_strain"]["exclusiveMinimum"], 0);
    assert_eq!(props["radius"]["x-unit"], "m");
    assert_eq!(props["nodes"]["x-basic"], true);
    assert!(props["damping"]["description"]
        .as_str()
        .unwrap()
        .contains("damping"));
    let kinds: Vec<_> = props["loading"]["oneOf"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            v["properties"]["kind"]["const"]
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect();
    assert_eq!(kinds, ["impact", "pressure", "plate"]);
    let order: Vec<_> = schema["x-order"].as_array().unwrap().iter().collect();
    assert_eq!(order.len(), props.as_object().unwrap().len());
    assert_eq!(order[0], "nodes");
}

#[test]
fn a_post_that_leaves_fields_out_gets_the_product_defaults() {
    let dir = TempDir::new("defaults");
    let s = Server::start(dir.path(), &[]);
    let id = s.submit(&json!({"nodes": 500, "max_time": 0.5}));
    let status = s.run_status(&id);
    let cfg = &status["config"];
    assert_eq!(cfg["nodes"], 500, "{status}");
    for name in [
        "bond_model",
        "cross_section",
        "thickness",
        "damping",
        "loading",
    ] {
        assert!(
            same(&cfg[name], &paper_impact()[name]),
            "{name}: {}",
            cfg[name]
        );
    }
    // A loading given is kept whole, not merged with the default's impact.
    let body = json!({"nodes": 500, "max_time": 0.5,
        "loading": {"kind": "pressure", "pressure_ratio": 0.5}});
    let id = s.submit(&body);
    let loading = &s.run_status(&id)["config"]["loading"];
    assert_eq!(loading["kind"], "pressure", "{loading}");
    assert_eq!(loading["pressure_ratio"], 0.5, "{loading}");
    assert!(loading.get("energy_ratio").is_none(), "{loading}");
    request(s.addr, "DELETE", &format!("/api/runs/{id}"), None);
}

#[test]
fn config_doc_prints_the_committed_docs_config_md() {
    let out = Command::new(binary()).arg("config-doc").output().unwrap();
    assert!(out.status.success());
    let committed = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/config.md");
    assert_eq!(
        String::from_utf8(out.stdout).unwrap(),
        std::fs::read_to_string(committed).unwrap()
    );
}
