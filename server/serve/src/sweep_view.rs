//! The JSON of a sweep (docs/studies.md): its state and progress, and with the detail its
//! points (each with its run's state and result), curves, F(m) per value and analysis.

use crate::registry::App;
use crate::sweep_book::{Point, Sweep};
use crate::sweep_results::{analysis, curves, mass_distributions, point_results};
use crate::sync::lock;
use serde_json::{json, Value};
use shellfrag_study::sweep_file::SweepRun;
use std::collections::BTreeMap;

/// The counts' names: the runs' states, `removed` (its run was deleted), `not_submitted`.
const COUNTED: [&str; 7] = [
    "queued",
    "running",
    "completed",
    "failed",
    "cancelled",
    "removed",
    "not_submitted",
];

/// What a point counts as: its run's state; an imported row is `completed`, a point that could
/// not get a run `failed`.
fn counted_as(app: &App, p: &Point) -> &'static str {
    match (&p.run, &p.row, &p.error) {
        (Some(id), _, _) => app.get(id).map_or("removed", |r| r.state().as_str()),
        (None, Some(_), _) => "completed",
        (None, None, Some(_)) => "failed",
        (None, None, None) => "not_submitted",
    }
}

/// A sweep's state: `imported` (rows of a sweep file), `cancelled`, `completed` (no point is
/// queued, running or waiting for a run), `running` (a run of it is), else `queued`. With the
/// counts of points by [`COUNTED`].
fn state(app: &App, sweep: &Sweep, points: &[Point]) -> (&'static str, Value) {
    let mut counts: BTreeMap<&str, usize> = COUNTED.iter().map(|&c| (c, 0)).collect();
    for p in points {
        *counts.entry(counted_as(app, p)).or_default() += 1;
    }
    let to_go = counts["queued"] + counts["running"] + counts["not_submitted"];
    let state = if sweep.imported.is_some() {
        "imported"
    } else if sweep.is_cancelled() {
        "cancelled"
    } else if to_go == 0 {
        "completed"
    } else if counts["running"] > 0 {
        "running"
    } else {
        "queued"
    };
    (state, json!(counts))
}

/// The sweep's state, plan and progress (what `GET /api/sweeps` lists).
pub fn sweep_summary(app: &App, sweep: &Sweep) -> Value {
    let points = lock(&sweep.points).clone();
    let (state, counts) = state(app, sweep, &points);
    let finished = points.len()
        - counts["queued"].as_u64().unwrap_or(0) as usize
        - counts["running"].as_u64().unwrap_or(0) as usize
        - counts["not_submitted"].as_u64().unwrap_or(0) as usize;
    json!({
        "id": sweep.id,
        "state": state,
        "created_at": sweep.created_at,
        "field": sweep.plan.field,
        "values": sweep.plan.values,
        "seeds": sweep.plan.seeds,
        "base": sweep.plan.base,
        "replay_frames": sweep.plan.replay_frames,
        "source": sweep.imported.as_ref().map(|i| i.file.clone()),
        "runs": points.len(),
        "counts": counts,
        "progress": if points.is_empty() { 1.0 } else { finished as f64 / points.len() as f64 },
        "links": {"self": format!("/api/sweeps/{}", sweep.id)},
    })
}

/// The summary with every point, the curves, F(m) per value and the analysis (or why there
/// is none: `analysis_note`). Reads finished runs' summaries: call it off the async workers.
pub fn sweep_detail(app: &App, sweep: &Sweep) -> Value {
    let mut v = sweep_summary(app, sweep);
    let results = point_results(app, sweep);
    let points = lock(&sweep.points).clone();
    let rows: Vec<Value> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let result = results
                .iter()
                .find(|(k, _)| *k == i)
                .map(|(_, r)| r.as_ref());
            let columns = sweep.imported.as_ref().map(|i| i.columns.as_slice());
            point_json(app, p, result, columns.unwrap_or(&[]))
        })
        .collect();
    v["points"] = json!(rows);
    v["curves"] = json!(curves(&results));
    v["mass_distributions"] = json!(mass_distributions(&results));
    let load = match sweep.imported {
        Some(_) => sweep_kind_of_rows(&results),
        None => sweep.plan.load_kind().ok().flatten(),
    };
    match analysis(sweep, load, &results) {
        Ok(a) => v["analysis"] = a.as_ref().clone(),
        Err(note) => {
            v["analysis"] = Value::Null;
            v["analysis_note"] = json!(note);
        }
    }
    v
}

/// An imported sweep file's rows are over its load.
fn sweep_kind_of_rows(
    results: &[(usize, std::sync::Arc<SweepRun>)],
) -> Option<shellfrag_study::loads::LoadKind> {
    results.first().and_then(|(_, r)| r.kind.parse().ok())
}

/// A point: its value and seed, its run (id, state, progress, links) or its error, and its
/// result (M_max/M_tot, Mbar/M_tot, fragments; an imported point: its row by column).
fn point_json(app: &App, p: &Point, result: Option<&SweepRun>, columns: &[String]) -> Value {
    let mut v = json!({"value": p.value, "seed": p.seed, "run": p.run, "error": p.error});
    if let Some(run) = p.run.as_deref().and_then(|id| app.get(id)) {
        let s = run.snapshot();
        v["state"] = json!(s.state);
        v["progress"] = json!(s.progress);
        v["error"] = json!(s.error.or(p.error.clone()));
        v["link"] = json!(format!("/api/runs/{}", run.id));
    } else if p.run.is_some() {
        v["state"] = json!("removed");
    } else if p.row.is_some() {
        v["state"] = json!("imported");
    }
    if let Some(r) = result {
        v["m_max"] = json!(r.m_max);
        v["mbar"] = json!(r.mbar);
        v["n_fragments"] = json!(r.n_fragments);
        v["n_nodes"] = json!(r.n_nodes);
    }
    if let Some(row) = &p.row {
        let fields: serde_json::Map<String, Value> = columns
            .iter()
            .zip(row.line.split(','))
            .map(|(c, f)| (c.to_string(), json!(f)))
            .collect();
        v["row"] = Value::Object(fields);
    }
    v
}
