//! What a sweep's finished runs show, with the studies' own tools: each run as the row a
//! sweep file would hold ([`SweepRun::of_summary`]), the curves M_max/M_tot and Mbar/M_tot
//! against the swept value (means over the seeds with their standard errors), F(m) at each
//! value, and for a sweep over a load the analysis of `shellfrag analyze` (x_c, the exponents
//! with bootstrap errors, the checks), made again only when more runs have finished.

use crate::registry::App;
use crate::status::RunState;
use crate::sweep_book::Sweep;
use crate::sync::lock;
use serde_json::{json, Value};
use shellfrag_study::analysis::{analyze_dataset, datasets, Options};
use shellfrag_study::loads::LoadKind;
use shellfrag_study::stats::mean_err;
use shellfrag_study::sweep_file::SweepRun;
use sim_core::{Loading, RunSummary};
use std::sync::Arc;

/// Values that need a finished run before a load sweep is analysed: the critical point is
/// sought between values, with a branch on each side.
pub const MIN_ANALYSIS_VALUES: usize = 4;

/// The result of each point that has one (imported row, or completed run), in point order,
/// with the point's index.
pub fn point_results(app: &App, sweep: &Sweep) -> Vec<(usize, Arc<SweepRun>)> {
    let points = lock(&sweep.points).clone();
    let kind = sweep_kind(sweep);
    let mut out = Vec::new();
    for (i, p) in points.iter().enumerate() {
        if let Some(row) = &p.row {
            out.push((i, row.clone()));
            continue;
        }
        let Some(id) = &p.run else { continue };
        if let Some(r) = lock(&sweep.results).get(id) {
            out.push((i, r.clone()));
            continue;
        }
        let Some(run) = app.get(id).filter(|r| r.state() == RunState::Completed) else {
            continue;
        };
        let summary: Option<RunSummary> = run
            .read_result("summary.json")
            .and_then(|b| serde_json::from_slice(&b).ok());
        if let Some(s) = summary {
            let r = Arc::new(SweepRun::of_summary(kind, p.value, &s));
            lock(&sweep.results).insert(id.clone(), r.clone());
            out.push((i, r));
        }
    }
    out
}

/// The loading kind of the sweep's runs (for the rows' `kind`).
fn sweep_kind(sweep: &Sweep) -> LoadKind {
    if let Some(p) = lock(&sweep.points).iter().find_map(|p| p.row.clone()) {
        return p.kind.parse().unwrap_or(LoadKind::Impact);
    }
    let cfg = sweep.plan.point_config(
        sweep.plan.values[0],
        sweep.plan.seeds[0],
        &Default::default(),
    );
    match cfg.map(|c| c.loading) {
        Ok(Loading::Pressure { .. }) => LoadKind::Pressure,
        Ok(Loading::Plate { .. }) => LoadKind::Plate,
        _ => LoadKind::Impact,
    }
}

/// Per swept value with results: its runs, M_max/M_tot and Mbar/M_tot as [mean, standard
/// error] over them.
pub fn curves(results: &[(usize, Arc<SweepRun>)]) -> Vec<Value> {
    let mut values: Vec<f64> = results.iter().map(|(_, r)| r.load).collect();
    values.sort_by(f64::total_cmp);
    values.dedup();
    values
        .iter()
        .map(|&v| {
            let at: Vec<&SweepRun> = results
                .iter()
                .filter(|(_, r)| r.load == v)
                .map(|(_, r)| r.as_ref())
                .collect();
            let mean = |f: fn(&SweepRun) -> f64| {
                let (m, e) = mean_err(&at.iter().map(|r| (f(r), 1.0)).collect::<Vec<_>>());
                json!([finite(m), finite(e)])
            };
            json!({"value": v, "runs": at.len(), "m_max": mean(|r| r.m_max), "mbar": mean(|r| r.mbar)})
        })
        .collect()
}

fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// F(m) per swept value (the analysis's per-realization density, all fragments but each run's
/// largest): `{value, n_nodes, bins: [[m / M_tot, F], ...]}`, the empty bins left out.
pub fn mass_distributions(results: &[(usize, Arc<SweepRun>)]) -> Vec<Value> {
    let runs: Vec<SweepRun> = results.iter().map(|(_, r)| r.as_ref().clone()).collect();
    let mut out = Vec::new();
    for ds in datasets(&runs, &Options::default()) {
        let weights = vec![1.0; ds.seeds.len()];
        for (li, &value) in ds.loads.iter().enumerate() {
            let bins: Vec<Value> = ds
                .mass_density(li, &weights)
                .into_iter()
                .filter(|(_, f, _)| *f > 0.0)
                .map(|(m, f, _)| json!([m, f]))
                .collect();
            out.push(json!({"value": value, "n_nodes": ds.n_nodes, "bins": bins}));
        }
    }
    out
}

/// The analysis of a load sweep (`{"datasets": [...]}` as in analysis.json), or why there is
/// none yet (`Err`). Cached until more runs have finished.
pub fn analysis(
    sweep: &Sweep,
    load: Option<LoadKind>,
    results: &[(usize, Arc<SweepRun>)],
) -> Result<Arc<Value>, String> {
    if load.is_none() {
        return Err(format!(
            "a sweep over {} gets the curves only: the analysis (x_c, exponents) is for sweeps over a load",
            sweep.plan.field
        ));
    }
    let mut values: Vec<f64> = results.iter().map(|(_, r)| r.load).collect();
    values.sort_by(f64::total_cmp);
    values.dedup();
    if values.len() < MIN_ANALYSIS_VALUES {
        return Err(format!(
            "waits for finished runs at {MIN_ANALYSIS_VALUES} values (has {})",
            values.len()
        ));
    }
    if let Some((n, a)) = lock(&sweep.analysis).as_ref() {
        if *n == results.len() {
            return Ok(a.clone());
        }
    }
    let runs: Vec<SweepRun> = results.iter().map(|(_, r)| r.as_ref().clone()).collect();
    let opts = Options::default();
    let found: Vec<Value> = datasets(&runs, &opts)
        .iter()
        .map(|ds| serde_json::to_value(analyze_dataset(ds, &opts)).unwrap_or(Value::Null))
        .collect();
    let a = Arc::new(json!({"n_runs": runs.len(), "datasets": found}));
    *lock(&sweep.analysis) = Some((results.len(), a.clone()));
    Ok(a)
}
