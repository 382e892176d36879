//! The JSON of a sweep (docs/studies.md): its state and progress, and with the detail its
//! points (each with its run's state and result), curves, F(m) per value and analysis.

use crate::registry::App;
use crate::status::RunState;
use crate::sweep_book::{Point, Sweep};
use crate::sweep_results::{analysis, curves, mass_distributions, point_results};
use crate::sync::lock;
use serde_json::{json, Value};
use shellfrag_study::sweep_file::SweepRun;

/// A sweep's state: `imported` (rows of a sweep file), `cancelled`, `completed` (every point
/// has a finished run, or could not get one), `running` (a run of it is), else `queued`.
/// With the counts of points by their run's state.
fn state(app: &App, sweep: &Sweep, points: &[Point]) -> (&'static str, Value) {
    let mut counts = [0usize; 5];
    let mut unsubmitted = 0;
    for p in points {
        match p
            .run
            .as_deref()
            .and_then(|id| app.get(id))
            .map(|r| r.state())
        {
            Some(s) => counts[s as usize] += 1,
            None if p.row.is_some() => counts[RunState::Completed as usize] += 1,
            None if p.run.is_some() || p.error.is_some() => counts[RunState::Failed as usize] += 1,
            None => unsubmitted += 1,
        }
    }
    let active = counts[RunState::Queued as usize] + counts[RunState::Running as usize];
    let state = if sweep.imported.is_some() {
        "imported"
    } else if sweep.is_cancelled() {
        "cancelled"
    } else if active + unsubmitted == 0 {
        "completed"
    } else if counts[RunState::Running as usize] > 0 {
        "running"
    } else {
        "queued"
    };
    let names = ["queued", "running", "completed", "failed", "cancelled"];
    let mut by_state = serde_json::Map::new();
    for (name, n) in names.iter().zip(counts) {
        by_state.insert(name.to_string(), json!(n));
    }
    by_state.insert("not_submitted".into(), json!(unsubmitted));
    (state, Value::Object(by_state))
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
