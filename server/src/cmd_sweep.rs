//! `shellfrag sweep`: a grid of loads x realizations, sharded and resumable.
//!
//! The grid is enumerated as run k = load_index * R + r (r = 0 .. R-1, seed = seed0 + r), so
//! every load uses the same R tessellations. `--shard i/n` runs the runs with k mod n == i.
//! Each finished run appends one row to the CSV and one line to the companion
//! `FILE.masses.jsonl` (flushed at once), so an interrupted sweep resumes where it stopped: on
//! start, runs whose (load, seed) are already present in both files are skipped.
//!
//! `--refine K` adds K loads after the grid where the mean M_max/M_tot drops most (see
//! refine.rs); their runs continue the enumeration (load index = grid loads + j) and are
//! sharded the same way. The choice needs every run of the grid: a shard reads the others'
//! CSVs given with `--refine-with` (run all shards without `--refine` first).

use crate::config_input::check_memory;
use crate::output::write_atomic;
use crate::refine;
use crate::CliError;
use indicatif::{ProgressBar, ProgressStyle};
use sim_core::config::apply_override;
use sim_core::{RunConfig, RunControl, RunSummary, Simulation, StopReason};
use std::collections::HashSet;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Which load is swept.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoadKind {
    Impact,
    Pressure,
}

impl LoadKind {
    pub fn name(self) -> &'static str {
        match self {
            LoadKind::Impact => "impact",
            LoadKind::Pressure => "pressure",
        }
    }
}

/// Options of this sub-command.
#[derive(clap::Args, Debug, Clone)]
pub struct SweepArgs {
    /// Base run configuration (JSON); without it the defaults are used.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override a field of the base config: `--set nodes=20000` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The load that is swept.
    #[arg(long, value_enum)]
    pub kind: LoadKind,
    /// Loads: `a:b:n` (n values from a to b, evenly spaced) or a list `a,b,c`. Natural units
    /// (E0/E*, P0/P*) unless --raw.
    #[arg(long)]
    pub loads: String,
    /// The loads are raw: impact velocity v0 (m/s) or pressure P0 (Pa).
    #[arg(long)]
    pub raw: bool,
    /// Realizations (seeds) per load.
    #[arg(long, default_value_t = 4)]
    pub realizations: u64,
    /// Seed of the first realization; realization r uses seed0 + r.
    #[arg(long, default_value_t = 1)]
    pub seed0: u64,
    /// Run only shard i of n (0 <= i < n): the runs k with k mod n == i.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Output CSV (one row per run); masses go to the same name with `.masses.jsonl`.
    #[arg(long)]
    pub out: PathBuf,
    /// Runs executed at the same time (default: number of cores). Each run is single-threaded.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// After the grid, add this many loads where the mean M_max/M_tot drops most.
    #[arg(long, default_value_t = 0)]
    pub refine: usize,
    /// With --refine and --shard: the CSVs of the other shards (read for the grid's results).
    #[arg(long, num_args = 1..)]
    pub refine_with: Vec<PathBuf>,
    /// No progress bar and no final line.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The CSV columns, in order.
pub const COLUMNS: &[&str] = &[
    "kind",
    "load",
    "load_raw",
    "seed",
    "n_nodes",
    "n_bonds",
    "m_max_over_m_tot",
    "mbar",
    "mbar_over_m_tot",
    "n_fragments",
    "m_tot",
    "m_node_mean",
    "broken_bonds",
    "stop_reason",
    "steps",
    "sim_time_natural",
    "energy_relative_residual",
    "damping",
    "wall_s",
    "cpu_s",
];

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

/// A computed load rounded to 12 significant digits, so that CSV round trips are exact (the
/// resume key is the bits of the load).
pub fn round_load(x: f64) -> f64 {
    format!("{x:.12e}").parse().expect("formatted float")
}

/// Parses `a:b:n` or `a,b,c`.
pub fn parse_loads(s: &str) -> Result<Vec<f64>, String> {
    let bad = |m: &str| format!("--loads `{s}`: {m}");
    let v: Vec<f64> = if s.contains(':') {
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("expected a:b:n"));
        }
        let a: f64 = parts[0]
            .trim()
            .parse()
            .map_err(|_| bad("a is not a number"))?;
        let b: f64 = parts[1]
            .trim()
            .parse()
            .map_err(|_| bad("b is not a number"))?;
        let n: usize = parts[2]
            .trim()
            .parse()
            .map_err(|_| bad("n is not a count"))?;
        if n == 0 {
            return Err(bad("n must be >= 1"));
        }
        if n == 1 {
            vec![a]
        } else {
            (0..n)
                .map(|k| round_load(a + (b - a) * k as f64 / (n - 1) as f64))
                .collect()
        }
    } else {
        s.split(',')
            .map(|t| t.trim().parse::<f64>().map_err(|_| bad("not a number")))
            .collect::<Result<_, _>>()?
    };
    if v.iter().any(|x| !x.is_finite() || *x < 0.0) {
        return Err(bad("loads must be finite and >= 0"));
    }
    Ok(v)
}

/// Parses `i/n`.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("--shard `{s}`: expected i/n"))?;
    let i: usize = i
        .trim()
        .parse()
        .map_err(|_| format!("--shard `{s}`: bad i"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("--shard `{s}`: bad n"))?;
    if n == 0 || i >= n {
        return Err(format!("--shard `{s}`: need 0 <= i < n"));
    }
    Ok((i, n))
}

/// The runs of shard (i, n) of the grid loads x realizations.
pub fn grid(loads: &[f64], realizations: u64, seed0: u64, shard: (usize, usize)) -> Vec<GridRun> {
    let mut out = Vec::new();
    for (li, &load) in loads.iter().enumerate() {
        for r in 0..realizations {
            let index = li * realizations as usize + r as usize;
            if index % shard.1 == shard.0 {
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

/// The base configuration as JSON: the file (or `{}`) plus the overrides.
pub fn base_value(
    path: Option<&Path>,
    overrides: &[String],
) -> Result<serde_json::Value, CliError> {
    let text = match path {
        Some(p) => std::fs::read_to_string(p)
            .map_err(|e| CliError::bad_input(format!("--config {}: {e}", p.display())))?,
        None => "{}".to_string(),
    };
    let mut value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| CliError::bad_input(format!("config: not valid JSON: {e}")))?;
    if !value.is_object() {
        return Err(CliError::bad_input("config: must be a JSON object"));
    }
    for o in overrides {
        apply_override(&mut value, o).map_err(|e| CliError::bad_input(e.to_string()))?;
    }
    Ok(value)
}

/// The config of one grid point: the base with the swept load (and seed) put in. For pressure,
/// `pressure_split` and `vent` of the base are kept.
pub fn run_config(
    base: &serde_json::Value,
    kind: LoadKind,
    raw: bool,
    load: f64,
    seed: u64,
) -> Result<RunConfig, CliError> {
    let mut v = base.clone();
    let old = v.get("loading").cloned().unwrap_or(serde_json::json!({}));
    let mut loading = serde_json::Map::new();
    loading.insert("kind".into(), kind.name().into());
    let field = match (kind, raw) {
        (LoadKind::Impact, false) => "energy_ratio",
        (LoadKind::Impact, true) => "velocity",
        (LoadKind::Pressure, false) => "pressure_ratio",
        (LoadKind::Pressure, true) => "pressure",
    };
    loading.insert(field.into(), load.into());
    if kind == LoadKind::Pressure {
        for k in ["pressure_split", "vent"] {
            if let Some(x) = old.get(k) {
                loading.insert(k.into(), x.clone());
            }
        }
    }
    let obj = v.as_object_mut().expect("base config is an object");
    obj.insert("loading".into(), serde_json::Value::Object(loading));
    obj.insert("seed".into(), seed.into());
    obj.insert("record".into(), false.into());
    let cfg = RunConfig::from_value(v).map_err(|e| CliError::bad_input(e.to_string()))?;
    check_memory(&cfg).map_err(|e| CliError::bad_input(e.to_string()))?;
    Ok(cfg)
}

fn stop_name(r: StopReason) -> &'static str {
    match r {
        StopReason::Relaxed => "relaxed",
        StopReason::TimeLimit => "time_limit",
        StopReason::AllBondsBroken => "all_bonds_broken",
        StopReason::Cancelled => "cancelled",
        StopReason::Diverged => "diverged",
    }
}

/// The CSV row of a finished run (without the newline).
/// `wall_s` and `cpu_s` are measured by the caller (set-up plus run).
pub fn csv_row(kind: LoadKind, load: f64, s: &RunSummary, wall_s: f64, cpu_s: f64) -> String {
    let m_tot: f64 = s.fragment_masses.iter().sum();
    let load_raw = match kind {
        LoadKind::Impact => s.load.velocity,
        LoadKind::Pressure => s.load.pressure,
    };
    format!(
        "{},{},{:e},{},{},{},{:e},{:e},{:e},{},{:e},{:e},{},{},{},{:e},{:e},{},{:.3},{:.3}",
        kind.name(),
        load,
        load_raw,
        s.config.seed,
        s.n_nodes,
        s.n_bonds,
        s.m_max_over_m_tot,
        s.mbar,
        if m_tot > 0.0 { s.mbar / m_tot } else { 0.0 },
        s.n_fragments,
        m_tot,
        m_tot / s.n_nodes.max(1) as f64,
        s.broken_bonds,
        stop_name(s.stop_reason),
        s.steps,
        s.sim_time_natural,
        s.energy.relative_residual,
        s.config.damping,
        wall_s,
        cpu_s
    )
}

/// The masses line of a finished run (JSON, without the newline).
pub fn masses_line(load: f64, s: &RunSummary) -> String {
    serde_json::json!({
        "load": load,
        "seed": s.config.seed,
        "n_nodes": s.n_nodes,
        "masses": s.fragment_masses,
    })
    .to_string()
}

/// The companion masses file of a CSV path.
pub fn masses_path(csv: &Path) -> PathBuf {
    let name = csv
        .file_name()
        .and_then(|s| s.to_str())
        .unwrap_or("sweep.csv");
    let stem = name.strip_suffix(".csv").unwrap_or(name);
    csv.with_file_name(format!("{stem}.masses.jsonl"))
}

/// Key of a run for resuming: the exact bits of the load and the seed.
fn key(load: f64, seed: u64) -> (u64, u64) {
    (load.to_bits(), seed)
}

/// Complete lines of a file (a torn last line without newline is dropped).
fn complete_lines(text: &str) -> Vec<&str> {
    let body = match text.rfind('\n') {
        Some(p) => &text[..p],
        None => "",
    };
    if body.is_empty() {
        Vec::new()
    } else {
        body.split('\n').collect()
    }
}

/// Reads what a previous, interrupted invocation left, keeps only runs present in both files
/// (rewriting them atomically if anything had to be dropped) and returns their keys.
fn resume_state(csv: &Path, masses: &Path) -> Result<HashSet<(u64, u64)>, String> {
    let header = COLUMNS.join(",");
    let csv_text = match std::fs::read_to_string(csv) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(format!("{}: {e}", csv.display())),
    };
    let masses_text = match std::fs::read_to_string(masses) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(format!("{}: {e}", masses.display())),
    };
    let csv_lines = complete_lines(&csv_text);
    if let Some(first) = csv_lines.first() {
        if *first != header {
            return Err(format!(
                "{}: exists with a different header; move it away or choose another --out",
                csv.display()
            ));
        }
    }
    let mut mass_keys = HashSet::new();
    let mut mass_lines = Vec::new();
    for l in complete_lines(&masses_text) {
        let Ok(v) = serde_json::from_str::<serde_json::Value>(l) else {
            continue;
        };
        let (Some(load), Some(seed)) = (v["load"].as_f64(), v["seed"].as_u64()) else {
            continue;
        };
        if mass_keys.insert(key(load, seed)) {
            mass_lines.push((key(load, seed), l));
        }
    }
    let mut done = HashSet::new();
    let mut kept_rows = Vec::new();
    for l in csv_lines.iter().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        if f.len() != COLUMNS.len() {
            continue;
        }
        let (Ok(load), Ok(seed)) = (f[1].parse::<f64>(), f[3].parse::<u64>()) else {
            continue;
        };
        let k = key(load, seed);
        if mass_keys.contains(&k) && done.insert(k) {
            kept_rows.push(*l);
        }
    }
    let kept_masses: Vec<&str> = mass_lines
        .iter()
        .filter(|(k, _)| done.contains(k))
        .map(|(_, l)| *l)
        .collect();
    let csv_clean = kept_rows.len() + 1 == csv_lines.len() && csv_text.ends_with('\n');
    let masses_clean = kept_masses.len() == complete_lines(&masses_text).len()
        && (masses_text.is_empty() || masses_text.ends_with('\n'));
    if !csv_text.is_empty() && !csv_clean || !masses_clean {
        let mut c = header.clone();
        c.push('\n');
        for r in &kept_rows {
            c.push_str(r);
            c.push('\n');
        }
        write_atomic(csv, c.as_bytes()).map_err(|e| format!("{}: {e}", csv.display()))?;
        let mut m = String::new();
        for l in &kept_masses {
            m.push_str(l);
            m.push('\n');
        }
        write_atomic(masses, m.as_bytes()).map_err(|e| format!("{}: {e}", masses.display()))?;
    }
    Ok(done)
}

/// Appends rows as runs finish.
struct Writer {
    csv: std::fs::File,
    masses: std::fs::File,
}

/// What a sweep did.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutcome {
    pub ran: usize,
    pub skipped: usize,
    pub diverged: usize,
    /// The loads added by --refine (ascending).
    pub refined: Vec<f64>,
}

/// Runs the sweep (the library entry point used by `reproduce` too).
pub fn run_sweep(args: &SweepArgs) -> Result<SweepOutcome, CliError> {
    let base = base_value(args.config.as_deref(), &args.set)?;
    let loads = parse_loads(&args.loads).map_err(CliError::bad_input)?;
    if args.realizations == 0 {
        return Err(CliError::bad_input("--realizations must be >= 1"));
    }
    let shard = match &args.shard {
        Some(s) => parse_shard(s).map_err(CliError::bad_input)?,
        None => (0, 1),
    };
    // Validate every grid config up front.
    for &l in &loads {
        run_config(&base, args.kind, args.raw, l, args.seed0)?;
    }
    if let Some(dir) = args.out.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)
                .map_err(|e| CliError::failure(format!("{}: {e}", dir.display())))?;
        }
    }
    let mut outcome = execute(
        args,
        &base,
        &grid(&loads, args.realizations, args.seed0, shard),
    )?;
    if args.refine > 0 {
        let mut inputs = vec![args.out.clone()];
        inputs.extend(args.refine_with.iter().cloned());
        let (runs, _, _) = crate::analysis::read_runs(&inputs).map_err(CliError::failure)?;
        let seeds: Vec<u64> = (0..args.realizations).map(|r| args.seed0 + r).collect();
        let means = refine::coarse_means(&runs, &loads, &seeds).map_err(|e| {
            CliError::failure(format!(
                "--refine: {e} (with --shard, pass the other shards' CSVs with --refine-with)"
            ))
        })?;
        let extra = refine::refined_loads(&loads, &means, args.refine);
        for &l in &extra {
            run_config(&base, args.kind, args.raw, l, args.seed0)?;
        }
        let first = loads.len() * args.realizations as usize;
        let all: Vec<f64> = loads.iter().chain(&extra).copied().collect();
        let todo: Vec<GridRun> = grid(&all, args.realizations, args.seed0, shard)
            .into_iter()
            .filter(|r| r.index >= first)
            .collect();
        let o = execute(args, &base, &todo)?;
        outcome.ran += o.ran;
        outcome.skipped += o.skipped;
        outcome.diverged += o.diverged;
        outcome.refined = extra;
    }
    Ok(outcome)
}

/// Runs those of `runs` that the CSV does not hold yet, appending their rows as they finish.
fn execute(
    args: &SweepArgs,
    base: &serde_json::Value,
    runs: &[GridRun],
) -> Result<SweepOutcome, CliError> {
    let mpath = masses_path(&args.out);
    let done = resume_state(&args.out, &mpath).map_err(CliError::failure)?;
    let todo: Vec<GridRun> = runs
        .iter()
        .copied()
        .filter(|r| !done.contains(&key(r.load, r.seed)))
        .collect();
    let skipped = runs.len() - todo.len();
    let open = |p: &Path| {
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(p)
            .map_err(|e| CliError::failure(format!("{}: {e}", p.display())))
    };
    let mut csv = open(&args.out)?;
    let masses = open(&mpath)?;
    if csv
        .metadata()
        .map_err(|e| CliError::failure(e.to_string()))?
        .len()
        == 0
    {
        writeln!(csv, "{}", COLUMNS.join(","))
            .and_then(|_| csv.flush())
            .map_err(|e| CliError::failure(format!("{}: {e}", args.out.display())))?;
    }
    let writer = Mutex::new(Writer { csv, masses });
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, 1024);
    let show = !args.quiet && std::io::stderr().is_terminal();
    let bar = if show {
        let b = ProgressBar::new(todo.len() as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} runs, eta {eta} {msg}",
            )
            .expect("valid template"),
        );
        Some(b)
    } else {
        None
    };
    let diverged = AtomicUsize::new(0);
    let run_one = |r: &GridRun| -> Result<(), CliError> {
        let cfg = run_config(base, args.kind, args.raw, r.load, r.seed)?;
        // Each simulation runs on its own single-threaded pool: runs are the parallel unit.
        let inner = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .map_err(|e| CliError::failure(format!("thread pool: {e}")))?;
        let t0 = std::time::Instant::now();
        let summary = inner.install(|| -> Result<(RunSummary, f64), CliError> {
            let c0 = thread_cpu_s();
            let mut sim = Simulation::new(&cfg).map_err(|e| {
                CliError::bad_input(format!("load {} seed {}: {e}", r.load, r.seed))
            })?;
            let s = sim.run(&mut [], &RunControl::default());
            Ok((s, thread_cpu_s() - c0))
        })?;
        let (summary, cpu_s) = summary;
        if summary.stop_reason == StopReason::Diverged {
            diverged.fetch_add(1, Ordering::Relaxed);
        }
        let row = csv_row(
            args.kind,
            r.load,
            &summary,
            t0.elapsed().as_secs_f64(),
            cpu_s,
        );
        let ml = masses_line(r.load, &summary);
        {
            let mut w = writer.lock().expect("writer lock");
            // Masses first: a run counts as done only once its CSV row exists.
            writeln!(w.masses, "{ml}")
                .and_then(|_| w.masses.flush())
                .and_then(|_| writeln!(w.csv, "{row}"))
                .and_then(|_| w.csv.flush())
                .map_err(|e| CliError::failure(format!("{}: {e}", args.out.display())))?;
        }
        if let Some(b) = &bar {
            b.set_message(format!("last: load {} seed {}", r.load, r.seed));
            b.inc(1);
        }
        Ok(())
    };
    // Plain threads taking the next run from a counter, not a rayon pool: a rayon worker that
    // waits in another pool's `install` picks up more runs meanwhile, so more than `jobs`
    // simulations ran at once (and each one's wall time included the others').
    let next = AtomicUsize::new(0);
    let error: Mutex<Option<CliError>> = Mutex::new(None);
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
    let result = match error.into_inner().expect("error slot") {
        Some(e) => Err(e),
        None => Ok(()),
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    result?;
    let diverged = diverged.into_inner();
    if !args.quiet {
        eprintln!(
            "sweep: {} runs done, {} already present (skipped), {} diverged -> {}",
            todo.len(),
            skipped,
            diverged,
            args.out.display()
        );
    }
    Ok(SweepOutcome {
        ran: todo.len(),
        skipped,
        diverged,
        refined: Vec::new(),
    })
}

pub fn main(args: SweepArgs) -> Result<(), CliError> {
    run_sweep(&args).map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(out: &Path, shard: Option<&str>) -> SweepArgs {
        SweepArgs {
            config: None,
            set: vec![
                "nodes=300".into(),
                "max_time=3".into(),
                "quiet_time=1".into(),
            ],
            kind: LoadKind::Impact,
            loads: "0.8,1.5".into(),
            raw: false,
            realizations: 3,
            seed0: 7,
            shard: shard.map(String::from),
            out: out.to_path_buf(),
            jobs: Some(2),
            refine: 0,
            refine_with: Vec::new(),
            quiet: true,
        }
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
    fn loads_and_shards_parse() {
        assert_eq!(parse_loads("1:2:3").unwrap(), vec![1.0, 1.5, 2.0]);
        assert_eq!(parse_loads("0.5, 1").unwrap(), vec![0.5, 1.0]);
        assert!(parse_loads("1:2").is_err());
        assert!(parse_loads("-1").is_err());
        assert_eq!(parse_shard("1/4").unwrap(), (1, 4));
        assert!(parse_shard("4/4").is_err());
        let g = grid(&[1.0, 2.0], 3, 10, (1, 2));
        assert_eq!(g.iter().map(|r| r.index).collect::<Vec<_>>(), vec![1, 3, 5]);
        assert_eq!(g[1].seed, 10);
        assert_eq!(g[1].load, 2.0);
    }

    #[test]
    fn shards_merge_to_the_unsharded_sweep() {
        let d = tmpdir("shards");
        let full = d.join("full.csv");
        run_sweep(&args(&full, None)).unwrap();
        let mut merged_rows = Vec::new();
        let mut merged_masses = Vec::new();
        for i in 0..3 {
            let p = d.join(format!("s{i}.csv"));
            run_sweep(&args(&p, Some(&format!("{i}/3")))).unwrap();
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
        run_sweep(&args(&full, None)).unwrap();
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
        let out = run_sweep(&args(&p, None)).unwrap();
        assert_eq!(out.skipped, 2);
        assert_eq!(out.ran, 4);
        assert_eq!(rows(&p), rows(&full));
        assert_eq!(masses(&p), masses(&full));
        // A second resume has nothing left to do.
        let again = run_sweep(&args(&p, None)).unwrap();
        assert_eq!((again.ran, again.skipped), (0, 6));
    }

    #[test]
    fn refined_shards_merge_to_the_refined_sweep() {
        let d = tmpdir("refine");
        let refined = |out: &Path, shard: Option<&str>, with: Vec<PathBuf>| SweepArgs {
            loads: "0.8,1.4,2.0".into(),
            realizations: 2,
            refine: 2,
            refine_with: with,
            ..args(out, shard)
        };
        let full = d.join("full.csv");
        let o = run_sweep(&refined(&full, None, Vec::new())).unwrap();
        assert_eq!(o.refined.len(), 2);
        assert_eq!((o.ran, o.skipped), (10, 0));
        let again = run_sweep(&refined(&full, None, Vec::new())).unwrap();
        assert_eq!(
            (again.ran, again.skipped, again.refined),
            (0, 10, o.refined.clone())
        );
        let paths: Vec<PathBuf> = (0..2).map(|i| d.join(format!("s{i}.csv"))).collect();
        for (i, p) in paths.iter().enumerate() {
            let shard = format!("{i}/2");
            run_sweep(&SweepArgs {
                refine: 0,
                ..refined(p, Some(&shard), Vec::new())
            })
            .unwrap();
        }
        // Without the other shard's rows the coarse grid is incomplete.
        assert!(run_sweep(&refined(&paths[0], Some("0/2"), Vec::new())).is_err());
        let mut merged = Vec::new();
        for (i, p) in paths.iter().enumerate() {
            let other = vec![paths[1 - i].clone()];
            let s = run_sweep(&refined(p, Some(&format!("{i}/2")), other)).unwrap();
            assert_eq!(s.refined, o.refined);
            merged.extend(rows(p));
        }
        merged.sort();
        assert_eq!(merged, rows(&full));
    }
}
