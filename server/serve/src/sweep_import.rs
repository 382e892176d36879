//! `shellfrag serve --import DIR`: the sweep files the CLI wrote (`shellfrag sweep`,
//! `reproduce`: `NAME.csv` with `NAME.masses.jsonl` beside it) shown as sweeps of their own,
//! read by the studies' one reader. Their points have rows, not runs; they are read at every
//! start and never written.

use crate::sweep_book::{Imported, Point, Sweep};
use crate::sweep_plan::SweepPlan;
use shellfrag_study::sweep_file::record::SweepRecord;
use shellfrag_study::sweep_file::{read_runs, COLUMNS};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The sweep CSVs of `dir` and of `dir/sweeps` (where `reproduce` puts them), by name: files
/// ending in `.csv` whose first line is a sweep file's header.
fn sweep_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for d in [dir.to_path_buf(), dir.join("sweeps")] {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.filter_map(Result::ok) {
            let p = e.path();
            let header = std::fs::read_to_string(&p)
                .ok()
                .and_then(|t| t.lines().next().map(str::to_string));
            let is_sweep = header.is_some_and(|h| h.starts_with(&COLUMNS[..4].join(",")));
            if p.extension().is_some_and(|x| x == "csv") && is_sweep {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The sweeps of the files in `dir` (an unreadable one is an error naming it); an empty list
/// if `dir` holds none.
pub fn import_dir(dir: &Path) -> Result<Vec<Arc<Sweep>>, String> {
    if !dir.is_dir() {
        return Err(format!("{}: not a directory", dir.display()));
    }
    let mut out = Vec::new();
    for file in sweep_files(dir) {
        let read = read_runs(std::slice::from_ref(&file))?;
        let stem = file
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let id: String = format!("import-{stem}")
            .chars()
            .map(
                |c| match c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                    true => c,
                    false => '_',
                },
            )
            .take(64)
            .collect();
        let record = SweepRecord::read(&file)?;
        let kind = read.runs.first().map_or("impact", |r| r.kind.as_str());
        let raw = record.as_ref().is_some_and(|r| r.raw);
        let field = match (kind, raw) {
            ("pressure", false) => "loading.pressure_ratio",
            ("pressure", true) => "loading.pressure",
            (_, false) => "loading.energy_ratio",
            (_, true) => "loading.velocity",
        };
        let mut values: Vec<f64> = read.runs.iter().map(|r| r.load).collect();
        values.sort_by(f64::total_cmp);
        values.dedup();
        let mut seeds: Vec<u64> = read.runs.iter().map(|r| r.seed).collect();
        seeds.sort();
        seeds.dedup();
        let points = read
            .runs
            .iter()
            .map(|r| Point {
                value: r.load,
                seed: r.seed,
                run: None,
                error: None,
                row: Some(Arc::new(r.clone())),
            })
            .collect();
        let plan = SweepPlan {
            base: record.map_or(serde_json::json!({}), |r| r.base),
            field: field.into(),
            values,
            seeds,
            replay_frames: false,
        };
        let created = std::fs::metadata(&file)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or(0.0, |d| d.as_secs_f64());
        let mut sweep = Sweep::with_points(id, None, plan, points, created);
        sweep.imported = Some(Imported {
            file: file.display().to_string(),
            columns: read.header.split(',').map(str::to_string).collect(),
        });
        out.push(Arc::new(sweep));
    }
    Ok(out)
}
