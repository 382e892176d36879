//! Running a sweep: a grid of loads x realizations, sharded and resumable.
//!
//! The grid is enumerated as run k = load_index * R + r (r = 0 .. R-1, seed = seed0 + r), so
//! every load uses the same R tessellations. A shard i/n runs the runs with k mod n == i.
//! Each finished run appends one row to the sweep file ([`crate::sweep_file`]), flushed at
//! once, so an interrupted sweep resumes where it stopped: on start, runs whose (load, seed)
//! are already in the file are skipped.
//!
//! `refine` adds loads after the grid where the mean M_max/M_tot drops most (see
//! [`crate::refine`]); their runs continue the enumeration (load index = grid loads + j) and
//! are sharded the same way. The choice needs every run of the grid: a shard reads the others'
//! CSVs given in `refine_with` (run all shards without `refine` first).

use crate::error::StudyError;
use crate::loads::LoadKind;
use crate::refine;
use crate::sweep_file::{
    csv_row, masses_line, masses_path, read_runs, resume_state, run_key, COLUMNS,
};
use indicatif::{ProgressBar, ProgressStyle};
use shellfrag_files::config::{check_config, Limits};
use sim_core::{Loading, RunConfig, RunControl, RunSummary, Simulation, StopReason};
use std::fs::File;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// What a sweep runs: a base configuration with one load swept over a grid, each load with
/// the same realizations (seeds).
#[derive(Clone, Debug)]
pub struct SweepSpec {
    /// The configuration every run starts from; its load and seed are replaced (for a pressure
    /// sweep the `pressure_split` and `vent` of a pressure loading are kept). Its ranges are
    /// checked once the load is put in.
    pub base: RunConfig,
    pub kind: LoadKind,
    /// The loads, in natural units (E0/E*, P0/P*) unless `raw`.
    pub loads: Vec<f64>,
    /// The loads are raw: impact velocity v0 (m/s) or pressure P0 (Pa).
    pub raw: bool,
    /// Realizations (seeds) per load, >= 1.
    pub realizations: u64,
    /// Seed of the first realization; realization r uses seed0 + r.
    pub seed0: u64,
    pub shard: Shard,
    /// The sweep CSV (one row per run); masses go to the same name with `.masses.jsonl`.
    pub out: PathBuf,
    /// Runs executed at the same time (each single-threaded); `None`: the number of cores.
    pub jobs: Option<usize>,
    /// After the grid, add this many loads where the mean M_max/M_tot drops most.
    pub refine: usize,
    /// With `refine` and a shard: the CSVs of the other shards (read for the grid's results).
    pub refine_with: Vec<PathBuf>,
    /// No progress bar and no final line.
    pub quiet: bool,
}

/// One shard of a sweep: the runs k with k mod count == index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { index: 0, count: 1 };
}

impl FromStr for Shard {
    type Err = String;
    /// `i/n` with 0 <= i < n.
    fn from_str(s: &str) -> Result<Shard, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}`: expected i/n"))?;
        let i: usize = i.trim().parse().map_err(|_| format!("`{s}`: bad i"))?;
        let n: usize = n.trim().parse().map_err(|_| format!("`{s}`: bad n"))?;
        if n == 0 || i >= n {
            return Err(format!("`{s}`: need 0 <= i < n"));
        }
        Ok(Shard { index: i, count: n })
    }
}

/// CPU time of the calling thread in seconds (Linux: /proc/thread-self/schedstat), NaN if
/// unknown. The sweep records it next to the wall time: on a shared machine it is the better
/// measure of what a run costs.
pub fn thread_cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|t| t.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// One grid point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridRun {
    pub index: usize,
    pub load: f64,
    pub seed: u64,
}

/// The runs of `shard` of the grid loads x realizations.
pub fn grid(loads: &[f64], realizations: u64, seed0: u64, shard: Shard) -> Vec<GridRun> {
    let mut out = Vec::new();
    for (li, &load) in loads.iter().enumerate() {
        for r in 0..realizations {
            let index = li * realizations as usize + r as usize;
            if index % shard.count == shard.index {
                out.push(GridRun {
                    index,
                    load,
                    seed: seed0 + r,
                });
            }
        }
    }
    out
}

/// A plate throw at `load` (E0/E*, or v0 in m/s when `raw`), keeping the base's plate settings
/// (gap, stiffness, friction) when the base is a plate throw.
fn plate_loading(base: &Loading, raw: bool, load: f64) -> Loading {
    let mut loading = match base {
        Loading::Plate { .. } => base.clone(),
        _ => Loading::plate(0.0),
    };
    if let Loading::Plate {
        velocity,
        energy_ratio,
        ..
    } = &mut loading
    {
        (*velocity, *energy_ratio) = if raw {
            (Some(load), None)
        } else {
            (None, Some(load))
        };
    }
    loading
}

/// The config of one grid point: the base with the swept load (and seed) put in, checked.
pub fn run_config(
    base: &RunConfig,
    kind: LoadKind,
    raw: bool,
    load: f64,
    seed: u64,
) -> Result<RunConfig, StudyError> {
    let loading = match (kind, raw) {
        (LoadKind::Impact, false) => Loading::impact(load),
        (LoadKind::Impact, true) => Loading::Impact {
            velocity: Some(load),
            energy_ratio: None,
        },
        (LoadKind::Plate, raw) => plate_loading(&base.loading, raw, load),
        (LoadKind::Pressure, _) => {
            let (pressure_split, vent) = match &base.loading {
                Loading::Pressure {
                    pressure_split,
                    vent,
                    ..
                } => (*pressure_split, *vent),
                Loading::Impact { .. } | Loading::Plate { .. } => Default::default(),
            };
            let (pressure, pressure_ratio) = match raw {
                true => (Some(load), None),
                false => (None, Some(load)),
            };
            Loading::Pressure {
                pressure,
                pressure_ratio,
                pressure_split,
                vent,
            }
        }
    };
    let cfg = RunConfig {
        loading,
        seed,
        record: false,
        ..base.clone()
    };
    check_config(&cfg, &Limits::default())?;
    Ok(cfg)
}

/// What a sweep did.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutcome {
    pub ran: usize,
    pub skipped: usize,
    pub diverged: usize,
    /// The loads added by refinement (ascending).
    pub refined: Vec<f64>,
}

/// Runs the sweep: the grid (of the spec's shard), then the refined loads.
pub fn run_sweep(spec: &SweepSpec) -> Result<SweepOutcome, StudyError> {
    if spec.realizations == 0 {
        return Err(StudyError::Input("realizations: must be >= 1".into()));
    }
    // Every grid config is checked before the first run.
    for &l in &spec.loads {
        run_config(&spec.base, spec.kind, spec.raw, l, spec.seed0)?;
    }
    if let Some(dir) = spec.out.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| StudyError::io(dir, e))?;
        }
    }
    let coarse = grid(&spec.loads, spec.realizations, spec.seed0, spec.shard);
    let mut outcome = execute(spec, &coarse)?;
    if spec.refine > 0 {
        let extra = refined_loads(spec)?;
        for &l in &extra {
            run_config(&spec.base, spec.kind, spec.raw, l, spec.seed0)?;
        }
        let first = spec.loads.len() * spec.realizations as usize;
        let all: Vec<f64> = spec.loads.iter().chain(&extra).copied().collect();
        let todo: Vec<GridRun> = grid(&all, spec.realizations, spec.seed0, spec.shard)
            .into_iter()
            .filter(|r| r.index >= first)
            .collect();
        let o = execute(spec, &todo)?;
        outcome.ran += o.ran;
        outcome.skipped += o.skipped;
        outcome.diverged += o.diverged;
        outcome.refined = extra;
    }
    Ok(outcome)
}

/// The loads refinement adds, from the coarse grid's rows in the sweep file (and the other
/// shards' files).
fn refined_loads(spec: &SweepSpec) -> Result<Vec<f64>, StudyError> {
    let mut inputs = vec![spec.out.clone()];
    inputs.extend(spec.refine_with.iter().cloned());
    let runs = read_runs(&inputs).map_err(StudyError::Failure)?.runs;
    let seeds: Vec<u64> = (0..spec.realizations).map(|r| spec.seed0 + r).collect();
    let means = refine::coarse_means(&runs, &spec.loads, &seeds).map_err(|e| {
        StudyError::Failure(format!(
            "refine: {e} (with a shard, pass the other shards' CSVs with --refine-with)"
        ))
    })?;
    Ok(refine::refined_loads(&spec.loads, &means, spec.refine))
}

/// Appends rows as runs finish.
struct Writer {
    csv: File,
    masses: File,
}

impl Writer {
    /// Opens the sweep file and its masses file for appending (the CSV header first if new).
    fn open(out: &Path) -> Result<Writer, StudyError> {
        let open = |p: &Path| {
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(p)
                .map_err(|e| StudyError::io(p, e))
        };
        let mut csv = open(out)?;
        let masses = open(&masses_path(out))?;
        if csv.metadata().map_err(|e| StudyError::io(out, e))?.len() == 0 {
            writeln!(csv, "{}", COLUMNS.join(","))
                .and_then(|_| csv.flush())
                .map_err(|e| StudyError::io(out, e))?;
        }
        Ok(Writer { csv, masses })
    }

    /// Masses first: a run counts as done only once its CSV row exists.
    fn append(&mut self, row: &str, masses: &str) -> std::io::Result<()> {
        writeln!(self.masses, "{masses}")?;
        self.masses.flush()?;
        writeln!(self.csv, "{row}")?;
        self.csv.flush()
    }
}

/// One run of the grid on its own single-threaded pool (runs are the parallel unit); returns
/// its summary, CPU seconds and wall seconds.
fn simulate(spec: &SweepSpec, r: &GridRun) -> Result<(RunSummary, f64, f64), StudyError> {
    let cfg = run_config(&spec.base, spec.kind, spec.raw, r.load, r.seed)?;
    let inner = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| StudyError::Failure(format!("thread pool: {e}")))?;
    let t0 = std::time::Instant::now();
    inner.install(|| {
        let c0 = thread_cpu_s();
        let mut sim = Simulation::new(&cfg)
            .map_err(|e| StudyError::Input(format!("load {} seed {}: {e}", r.load, r.seed)))?;
        let s = sim.run(&mut [], &RunControl::default());
        Ok((s, thread_cpu_s() - c0, t0.elapsed().as_secs_f64()))
    })
}

fn progress_bar(spec: &SweepSpec, runs: usize) -> Option<ProgressBar> {
    if spec.quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let b = ProgressBar::new(runs as u64);
    b.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs, eta {eta} {msg}",
        )
        .expect("valid template"),
    );
    Some(b)
}

/// Runs those of `runs` that the sweep file does not hold yet, appending their rows as they
/// finish.
fn execute(spec: &SweepSpec, runs: &[GridRun]) -> Result<SweepOutcome, StudyError> {
    let done = resume_state(&spec.out).map_err(StudyError::Failure)?;
    let todo: Vec<GridRun> = runs
        .iter()
        .copied()
        .filter(|r| !done.contains(&run_key(r.load, r.seed)))
        .collect();
    let skipped = runs.len() - todo.len();
    let writer = Mutex::new(Writer::open(&spec.out)?);
    let bar = progress_bar(spec, todo.len());
    let diverged = AtomicUsize::new(0);
    let run_one = |r: &GridRun| -> Result<(), StudyError> {
        let (summary, cpu_s, wall_s) = simulate(spec, r)?;
        if summary.stop_reason == StopReason::Diverged {
            diverged.fetch_add(1, Ordering::Relaxed);
        }
        let row = csv_row(spec.kind, r.load, &summary, wall_s, cpu_s);
        let ml = masses_line(r.load, &summary);
        writer
            .lock()
            .expect("writer lock")
            .append(&row, &ml)
            .map_err(|e| StudyError::io(&spec.out, e))?;
        if let Some(b) = &bar {
            b.set_message(format!("last: load {} seed {}", r.load, r.seed));
            b.inc(1);
        }
        Ok(())
    };
    let jobs = spec
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, 1024);
    let result = run_in_turn(&todo, jobs, run_one);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    result?;
    let diverged = diverged.into_inner();
    if !spec.quiet {
        eprintln!(
            "sweep: {} runs done, {} already present (skipped), {} diverged -> {}",
            todo.len(),
            skipped,
            diverged,
            spec.out.display()
        );
    }
    Ok(SweepOutcome {
        ran: todo.len(),
        skipped,
        diverged,
        refined: Vec::new(),
    })
}

/// `run_one` on every run, `jobs` at a time; the first error stops the others from starting
/// new runs. Plain threads taking the next run from a counter, not a rayon pool: a rayon
/// worker that waits in another pool's `install` picks up more runs meanwhile, so more than
/// `jobs` simulations ran at once (and each one's wall time included the others').
fn run_in_turn(
    todo: &[GridRun],
    jobs: usize,
    run_one: impl Fn(&GridRun) -> Result<(), StudyError> + Sync,
) -> Result<(), StudyError> {
    let next = AtomicUsize::new(0);
    let error: Mutex<Option<StudyError>> = Mutex::new(None);
    std::thread::scope(|sc| {
        for _ in 0..jobs.min(todo.len()) {
            sc.spawn(|| {
                while error.lock().expect("error slot").is_none() {
                    let Some(r) = todo.get(next.fetch_add(1, Ordering::Relaxed)) else {
                        break;
                    };
                    if let Err(e) = run_one(r) {
                        error.lock().expect("error slot").get_or_insert(e);
                    }
                }
            });
        }
    });
    match error.into_inner().expect("error slot") {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(out: &Path, shard: Shard) -> SweepSpec {
        SweepSpec {
            base: RunConfig {
                nodes: 300,
                max_time: 3.0,
                quiet_time: 1.0,
                ..RunConfig::default()
            },
            kind: LoadKind::Impact,
            loads: vec![0.8, 1.5],
            raw: false,
            realizations: 3,
            seed0: 7,
            shard,
            out: out.to_path_buf(),
            jobs: Some(2),
            refine: 0,
            refine_with: Vec::new(),
            quiet: true,
        }
    }

    fn shard(s: &str) -> Shard {
        s.parse().unwrap()
    }

    /// Rows sorted, without the wall and CPU time columns (the only non-deterministic ones).
    fn rows(p: &Path) -> Vec<String> {
        let t = std::fs::read_to_string(p).unwrap();
        let mut v: Vec<String> = t
            .lines()
            .skip(1)
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                f[..f.len() - 2].join(",")
            })
            .collect();
        v.sort();
        v
    }

    fn masses(p: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_to_string(masses_path(p))
            .unwrap()
            .lines()
            .map(String::from)
            .collect();
        v.sort();
        v
    }

    fn tmpdir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("shellfrag-sweep-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn shards_and_the_grid() {
        assert_eq!(shard("1/4"), Shard { index: 1, count: 4 });
        assert!("4/4".parse::<Shard>().is_err());
        assert!("1".parse::<Shard>().is_err());
        let g = grid(&[1.0, 2.0], 3, 10, shard("1/2"));
        assert_eq!(g.iter().map(|r| r.index).collect::<Vec<_>>(), vec![1, 3, 5]);
        assert_eq!(g[1].seed, 10);
        assert_eq!(g[1].load, 2.0);
    }

    #[test]
    fn a_pressure_sweep_keeps_the_base_split_and_vent() {
        let base = RunConfig {
            loading: Loading::Pressure {
                pressure: None,
                pressure_ratio: None,
                pressure_split: sim_core::PressureSplit::Barycentric,
                vent: true,
            },
            ..RunConfig::default()
        };
        let c = run_config(&base, LoadKind::Pressure, false, 0.5, 3).unwrap();
        assert_eq!(
            c.loading,
            Loading::Pressure {
                pressure: None,
                pressure_ratio: Some(0.5),
                pressure_split: sim_core::PressureSplit::Barycentric,
                vent: true,
            }
        );
        assert_eq!((c.seed, c.record), (3, false));
        let c = run_config(&base, LoadKind::Impact, true, 2.0, 1).unwrap();
        assert_eq!(
            c.loading,
            Loading::Impact {
                velocity: Some(2.0),
                energy_ratio: None
            }
        );
        let e = run_config(&base, LoadKind::Impact, false, -1.0, 1).unwrap_err();
        assert!(e.to_string().contains("loading.energy_ratio"), "{e}");
    }

    #[test]
    fn a_plate_sweep_keeps_the_base_plate() {
        let plate = Loading::Plate {
            velocity: None,
            energy_ratio: Some(9.0),
            gap: 0.2,
            contact_stiffness: 3.0,
            friction: 0.4,
        };
        let base = RunConfig {
            loading: plate.clone(),
            ..RunConfig::default()
        };
        let c = run_config(&base, LoadKind::Plate, true, 0.7, 2).unwrap();
        let Loading::Plate {
            velocity,
            energy_ratio,
            gap,
            contact_stiffness,
            friction,
        } = c.loading
        else {
            panic!("a plate loading, got {:?}", c.loading)
        };
        assert_eq!((velocity, energy_ratio), (Some(0.7), None));
        assert_eq!((gap, contact_stiffness, friction), (0.2, 3.0, 0.4));
        let c = run_config(&RunConfig::default(), LoadKind::Plate, false, 0.3, 1).unwrap();
        assert_eq!(c.loading, Loading::plate(0.3));
    }

    #[test]
    fn shards_merge_to_the_unsharded_sweep() {
        let d = tmpdir("shards");
        let full = d.join("full.csv");
        run_sweep(&spec(&full, Shard::ALL)).unwrap();
        let mut merged_rows = Vec::new();
        let mut merged_masses = Vec::new();
        for i in 0..3 {
            let p = d.join(format!("s{i}.csv"));
            run_sweep(&spec(&p, shard(&format!("{i}/3")))).unwrap();
            merged_rows.extend(rows(&p));
            merged_masses.extend(masses(&p));
        }
        merged_rows.sort();
        merged_masses.sort();
        assert_eq!(rows(&full).len(), 6);
        assert_eq!(merged_rows, rows(&full));
        assert_eq!(merged_masses, masses(&full));
    }

    #[test]
    fn interrupted_sweep_resumes_without_redoing_runs() {
        let d = tmpdir("resume");
        let full = d.join("full.csv");
        run_sweep(&spec(&full, Shard::ALL)).unwrap();
        // Simulate an interruption: keep the header, 2 complete rows and a torn third row; the
        // masses file has one extra (orphan) line.
        let text = std::fs::read_to_string(&full).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let p = d.join("part.csv");
        std::fs::write(
            &p,
            format!(
                "{}\n{}\n{}\n{}",
                lines[0],
                lines[1],
                lines[2],
                &lines[3][..10]
            ),
        )
        .unwrap();
        let mtext = std::fs::read_to_string(masses_path(&full)).unwrap();
        let mlines: Vec<&str> = mtext.lines().collect();
        let keep: Vec<&str> = mlines
            .iter()
            .copied()
            .filter(|m| {
                let v: serde_json::Value = serde_json::from_str(m).unwrap();
                [lines[1], lines[2], lines[3]].iter().any(|row| {
                    let f: Vec<&str> = row.split(',').collect();
                    f[1].parse::<f64>().unwrap() == v["load"].as_f64().unwrap()
                        && f[3].parse::<u64>().unwrap() == v["seed"].as_u64().unwrap()
                })
            })
            .collect();
        assert_eq!(keep.len(), 3);
        std::fs::write(masses_path(&p), keep.join("\n") + "\n").unwrap();
        let out = run_sweep(&spec(&p, Shard::ALL)).unwrap();
        assert_eq!(out.skipped, 2);
        assert_eq!(out.ran, 4);
        assert_eq!(rows(&p), rows(&full));
        assert_eq!(masses(&p), masses(&full));
        // A second resume has nothing left to do.
        let again = run_sweep(&spec(&p, Shard::ALL)).unwrap();
        assert_eq!((again.ran, again.skipped), (0, 6));
    }

    #[test]
    fn refined_shards_merge_to_the_refined_sweep() {
        let d = tmpdir("refine");
        let refined = |out: &Path, s: Shard, with: Vec<PathBuf>| SweepSpec {
            loads: vec![0.8, 1.4, 2.0],
            realizations: 2,
            refine: 2,
            refine_with: with,
            ..spec(out, s)
        };
        let full = d.join("full.csv");
        let o = run_sweep(&refined(&full, Shard::ALL, Vec::new())).unwrap();
        assert_eq!(o.refined.len(), 2);
        assert_eq!((o.ran, o.skipped), (10, 0));
        let again = run_sweep(&refined(&full, Shard::ALL, Vec::new())).unwrap();
        assert_eq!(
            (again.ran, again.skipped, again.refined),
            (0, 10, o.refined.clone())
        );
        let paths: Vec<PathBuf> = (0..2).map(|i| d.join(format!("s{i}.csv"))).collect();
        for (i, p) in paths.iter().enumerate() {
            run_sweep(&SweepSpec {
                refine: 0,
                ..refined(p, shard(&format!("{i}/2")), Vec::new())
            })
            .unwrap();
        }
        // Without the other shard's rows the coarse grid is incomplete.
        assert!(run_sweep(&refined(&paths[0], shard("0/2"), Vec::new())).is_err());
        let mut merged = Vec::new();
        for (i, p) in paths.iter().enumerate() {
            let other = vec![paths[1 - i].clone()];
            let s = run_sweep(&refined(p, shard(&format!("{i}/2")), other)).unwrap();
            assert_eq!(s.refined, o.refined);
            merged.extend(rows(p));
        }
        merged.sort();
        assert_eq!(merged, rows(&full));
    }
}
