//! The sweeps of this server and of the ones before it: each is its plan and its points
//! (value, seed, and the run that computes it once it has one), kept in
//! `<data-dir>/sweeps/<id>/sweep.json`, rewritten atomically whenever a point gets a run or
//! the sweep is cancelled, so that a restarted server finds every sweep where it stood
//! ([`crate::sweep_feed`] resumes it). Sweeps imported from the CLI's sweep files
//! ([`crate::sweep_import`]) live in memory only: their points have rows, not runs.

use crate::run::{now_s, valid_id};
use crate::sweep_plan::SweepPlan;
use crate::sync::lock;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use shellfrag_files::output::write_atomic;
use shellfrag_study::sweep_file::SweepRun;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// One point of a sweep.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Point {
    pub value: f64,
    pub seed: u64,
    /// The run of this point, once it was submitted.
    pub run: Option<String>,
    /// Why the point could not be submitted (its config no longer passes this server's limits).
    #[serde(default)]
    pub error: Option<String>,
    /// The row of an imported sweep file (no run behind it).
    #[serde(skip)]
    pub row: Option<Arc<SweepRun>>,
}

/// What sweep.json holds.
#[derive(Serialize, Deserialize)]
struct Saved {
    id: String,
    created_at: f64,
    cancelled: bool,
    plan: SweepPlan,
    points: Vec<Point>,
}

/// The sweep file an imported sweep was read from.
#[derive(Clone, Debug)]
pub struct Imported {
    pub file: String,
    /// Its CSV header's columns (the rows' fields, in order).
    pub columns: Vec<String>,
}

pub struct Sweep {
    pub id: String,
    /// `<data-dir>/sweeps/<id>`; `None` for an imported sweep.
    pub dir: Option<PathBuf>,
    pub plan: SweepPlan,
    pub created_at: f64,
    pub points: Mutex<Vec<Point>>,
    pub cancelled: AtomicBool,
    /// Where an imported sweep was read from.
    pub imported: Option<Imported>,
    /// Finished runs' results, by run id (read once from their summary.json).
    pub(crate) results: Mutex<HashMap<String, Arc<SweepRun>>>,
    /// The last analysis, with the number of runs it was made from.
    pub(crate) analysis: Mutex<Option<(usize, Arc<Value>)>>,
}

impl Sweep {
    /// A new sweep of `plan`: every value with every seed, values outermost.
    pub fn new(id: String, dir: Option<PathBuf>, plan: SweepPlan) -> Sweep {
        let points = plan
            .values
            .iter()
            .flat_map(|&value| {
                plan.seeds.iter().map(move |&seed| Point {
                    value,
                    seed,
                    run: None,
                    error: None,
                    row: None,
                })
            })
            .collect();
        Sweep::with_points(id, dir, plan, points, now_s())
    }

    pub fn with_points(
        id: String,
        dir: Option<PathBuf>,
        plan: SweepPlan,
        points: Vec<Point>,
        created_at: f64,
    ) -> Sweep {
        Sweep {
            id,
            dir,
            plan,
            created_at,
            points: Mutex::new(points),
            cancelled: AtomicBool::new(false),
            imported: None,
            results: Mutex::default(),
            analysis: Mutex::default(),
        }
    }

    pub fn is_cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Acquire)
    }

    /// Writes sweep.json atomically (an imported sweep has none).
    pub fn save(&self) -> std::io::Result<()> {
        let Some(dir) = &self.dir else {
            return Ok(());
        };
        let saved = Saved {
            id: self.id.clone(),
            created_at: self.created_at,
            cancelled: self.is_cancelled(),
            plan: self.plan.clone(),
            points: lock(&self.points).clone(),
        };
        std::fs::create_dir_all(dir)?;
        let bytes = serde_json::to_vec_pretty(&saved).map_err(std::io::Error::other)?;
        write_atomic(&dir.join("sweep.json"), &bytes)
    }

    /// [`Sweep::save`], logging a failure (the sweep goes on in memory).
    pub fn save_logged(&self) {
        if let Err(e) = self.save() {
            tracing::error!(sweep = %self.id, "writing sweep.json: {e}");
        }
    }
}

/// Every sweep, by id.
pub struct SweepBook {
    dir: PathBuf,
    sweeps: Mutex<BTreeMap<String, Arc<Sweep>>>,
}

impl SweepBook {
    /// Loads the sweeps under `<data-dir>/sweeps/`; one whose sweep.json does not read is
    /// logged and left where it is.
    pub fn open(data_dir: &Path) -> std::io::Result<SweepBook> {
        let dir = data_dir.join("sweeps");
        std::fs::create_dir_all(&dir)?;
        let mut sweeps = BTreeMap::new();
        for entry in std::fs::read_dir(&dir)? {
            let entry = entry?;
            let id = entry.file_name().to_string_lossy().to_string();
            if !valid_id(&id) || !entry.path().is_dir() {
                continue;
            }
            crate::data_dir::remove_leftovers(&entry.path());
            match load(&entry.path()) {
                Ok(s) => {
                    sweeps.insert(id, Arc::new(s));
                }
                Err(e) => tracing::warn!(sweep = %id, "not loaded: {e}"),
            }
        }
        if !sweeps.is_empty() {
            tracing::info!("{} persisted sweep(s) loaded", sweeps.len());
        }
        Ok(SweepBook {
            dir,
            sweeps: Mutex::new(sweeps),
        })
    }

    /// The directory of sweep `id`.
    pub fn sweep_dir(&self, id: &str) -> PathBuf {
        self.dir.join(id)
    }

    pub fn insert(&self, sweep: Arc<Sweep>) {
        lock(&self.sweeps).insert(sweep.id.clone(), sweep);
    }

    pub fn get(&self, id: &str) -> Option<Arc<Sweep>> {
        lock(&self.sweeps).get(id).cloned()
    }

    /// All sweeps, newest first.
    pub fn list(&self) -> Vec<Arc<Sweep>> {
        lock(&self.sweeps).values().rev().cloned().collect()
    }

    /// Removes a sweep and its directory (its runs stay: they are ordinary runs).
    pub fn remove(&self, sweep: &Sweep) -> std::io::Result<()> {
        lock(&self.sweeps).remove(&sweep.id);
        match &sweep.dir {
            Some(dir) => std::fs::remove_dir_all(dir),
            None => Ok(()),
        }
    }
}

fn load(dir: &Path) -> Result<Sweep, String> {
    let bytes = std::fs::read(dir.join("sweep.json")).map_err(|e| format!("sweep.json: {e}"))?;
    let saved: Saved = serde_json::from_slice(&bytes).map_err(|e| format!("sweep.json: {e}"))?;
    let sweep = Sweep::with_points(
        saved.id,
        Some(dir.to_path_buf()),
        saved.plan,
        saved.points,
        saved.created_at,
    );
    sweep.cancelled.store(saved.cancelled, Ordering::Release);
    Ok(sweep)
}
