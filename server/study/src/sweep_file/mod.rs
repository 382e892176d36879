//! The sweep file: one CSV row per finished run ([`COLUMNS`]) and, in the companion
//! `FILE.masses.jsonl`, one JSON line with the run's fragment masses. Written by appending
//! (masses first: a run counts as done once its CSV row exists, so a killed sweep leaves at
//! most a line to drop), read back by [`SweepFile::parse`], the only reader: resuming an
//! interrupted sweep ([`resume_state`]) and the analysis ([`read_runs`]) both go through it.

pub mod record;

use crate::loads::LoadKind;
use record::{companion_path, describe, SweepRecord};
use shellfrag_files::output::write_atomic;
use sim_core::{RunSummary, StopReason};
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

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
    "broken_fraction",
    "boundary_fraction",
    "crack_clusters",
    "time_to_half",
    "time_to_90",
    "wall_s",
    "cpu_s",
];

fn stop_name(r: StopReason) -> &'static str {
    match r {
        StopReason::Relaxed => "relaxed",
        StopReason::TimeLimit => "time_limit",
        StopReason::AllBondsBroken => "all_bonds_broken",
        StopReason::Cancelled => "cancelled",
        StopReason::Diverged => "diverged",
    }
}

/// Columns that hold a count (an unsigned integer); `kind` and `stop_reason` hold names, the
/// others numbers.
const COUNT_COLUMNS: &[&str] = &[
    "seed",
    "n_nodes",
    "n_bonds",
    "n_fragments",
    "broken_bonds",
    "steps",
    "crack_clusters",
];

/// Whether the fields of a CSV row (in [`COLUMNS`] order) are each what [`csv_row`] writes
/// there: a resumed sweep keeps only such rows, so a row garbled in place is run again
/// rather than kept with a value nobody computed.
pub fn row_is_whole(fields: &[&str]) -> bool {
    let kinds = [LoadKind::Impact, LoadKind::Pressure, LoadKind::Plate].map(LoadKind::name);
    let stops = [
        StopReason::Relaxed,
        StopReason::TimeLimit,
        StopReason::AllBondsBroken,
        StopReason::Cancelled,
        StopReason::Diverged,
    ]
    .map(stop_name);
    fields.len() == COLUMNS.len()
        && COLUMNS.iter().zip(fields).all(|(&c, &f)| match c {
            "kind" => kinds.contains(&f),
            "stop_reason" => stops.contains(&f),
            c if COUNT_COLUMNS.contains(&c) => f.parse::<u64>().is_ok(),
            _ => f.parse::<f64>().is_ok(),
        })
}

/// The CSV row of a finished run (without the newline).
/// `wall_s` and `cpu_s` are measured by the caller (set-up plus run).
pub fn csv_row(kind: LoadKind, load: f64, s: &RunSummary, wall_s: f64, cpu_s: f64) -> String {
    let m_tot: f64 = s.fragment_masses.iter().sum();
    let load_raw = match kind {
        LoadKind::Impact | LoadKind::Plate => s.load.velocity,
        LoadKind::Pressure => s.load.pressure,
    };
    format!(
        "{},{},{:e},{},{},{},{:e},{:e},{:e},{},{:e},{:e},{},{},{},{:e},{:e},{},{:e},{:e},{},{:e},{:e},{:.3},{:.3}",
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
        s.cracks.broken_fraction,
        s.cracks.boundary_fraction,
        s.cracks.clusters,
        s.cracks.time_to_half.unwrap_or(f64::NAN),
        s.cracks.time_to_90.unwrap_or(f64::NAN),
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
    companion_path(csv, "masses.jsonl")
}

/// Key of a run for resuming: the exact bits of the load and the seed.
pub fn run_key(load: f64, seed: u64) -> (u64, u64) {
    (load.to_bits(), seed)
}

/// Complete lines of a file (a torn last line without newline is dropped).
fn complete_lines(text: &str) -> Vec<&str> {
    match text.rfind('\n') {
        Some(p) if p > 0 => text[..p].split('\n').collect(),
        _ => Vec::new(),
    }
}

/// One line of the masses file.
#[derive(Clone, Debug)]
pub struct MassesLine<'a> {
    pub load: f64,
    pub seed: u64,
    /// 0 if the line does not say.
    pub n_nodes: usize,
    /// As written: fragment masses in kg.
    pub masses: Vec<f64>,
    pub line: &'a str,
}

/// A sweep file and its masses file as read: complete lines only (a torn last line, which a
/// killed sweep can leave, is not part of it); masses lines without a load and a seed are left
/// out.
pub struct SweepFile<'a> {
    /// The first line of the CSV, if it has one.
    pub header: Option<&'a str>,
    /// The CSV lines after the header.
    pub rows: Vec<&'a str>,
    pub masses: Vec<MassesLine<'a>>,
    /// Whether both texts are exactly their complete lines (nothing torn, nothing unreadable).
    pub clean: bool,
}

impl<'a> SweepFile<'a> {
    pub fn parse(csv: &'a str, masses: &'a str) -> SweepFile<'a> {
        let csv_lines = complete_lines(csv);
        let mass_lines = complete_lines(masses);
        let parsed: Vec<MassesLine> = mass_lines.iter().filter_map(|l| parse_masses(l)).collect();
        let whole = |text: &str| text.is_empty() || text.ends_with('\n');
        SweepFile {
            header: csv_lines.first().copied(),
            rows: csv_lines.iter().skip(1).copied().collect(),
            clean: whole(csv) && whole(masses) && parsed.len() == mass_lines.len(),
            masses: parsed,
        }
    }
}

/// A masses line as [`masses_line`] writes it (`n_nodes` may be missing, from before it was
/// written); a line with another key or a mass that is not a number is unreadable, so a
/// garbled line is never read as a run without fragments.
fn parse_masses(line: &str) -> Option<MassesLine<'_>> {
    let v: serde_json::Value = serde_json::from_str(line).ok()?;
    let known = ["load", "seed", "n_nodes", "masses"];
    if !v.as_object()?.keys().all(|k| known.contains(&k.as_str())) {
        return None;
    }
    let n_nodes = match v.get("n_nodes") {
        None => 0,
        Some(n) => n.as_u64()? as usize,
    };
    let masses = v["masses"].as_array()?;
    Some(MassesLine {
        load: v["load"].as_f64()?,
        seed: v["seed"].as_u64()?,
        n_nodes,
        masses: masses.iter().map(|x| x.as_f64()).collect::<Option<_>>()?,
        line,
    })
}

/// A file's text, or "" if it does not exist.
fn text_or_empty(p: &Path) -> Result<String, String> {
    match std::fs::read_to_string(p) {
        Ok(t) => Ok(t),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(String::new()),
        Err(e) => Err(format!("{}: {e}", p.display())),
    }
}

/// Whether a masses line holds the fragments its (whole) row counts: as many as
/// `n_fragments`, adding up to `m_tot`. A line whose numbers were garbled into other valid
/// JSON (a comma in a mass splits it in two) then no longer passes for its run's.
fn agrees(row: &[&str], m: &MassesLine) -> bool {
    let column = |name: &str| COLUMNS.iter().position(|c| *c == name).map(|i| row[i]);
    let count = column("n_fragments").and_then(|v| v.parse::<usize>().ok());
    let total = column("m_tot").and_then(|v| v.parse::<f64>().ok());
    let sum: f64 = m.masses.iter().sum();
    count == Some(m.masses.len())
        && total.is_some_and(|t| (sum - t).abs() <= 1e-12 * t.abs().max(f64::MIN_POSITIVE))
}

/// Reads what a previous, interrupted invocation left, keeps only runs present in both files
/// (rewriting them atomically if anything had to be dropped) and returns their keys.
pub fn resume_state(csv: &Path) -> Result<HashSet<(u64, u64)>, String> {
    let masses = masses_path(csv);
    let header = COLUMNS.join(",");
    let (csv_text, masses_text) = (text_or_empty(csv)?, text_or_empty(&masses)?);
    let file = SweepFile::parse(&csv_text, &masses_text);
    if file.header.is_some_and(|h| h != header) {
        return Err(format!(
            "{}: exists with a different header; move it away or choose another --out",
            csv.display()
        ));
    }
    let mut by_key: BTreeMap<(u64, u64), &MassesLine> = BTreeMap::new();
    let mass_lines: Vec<_> = file
        .masses
        .iter()
        .filter(|m| by_key.insert(run_key(m.load, m.seed), m).is_none())
        .collect();
    let mut done = HashSet::new();
    let mut kept_rows = Vec::new();
    for l in &file.rows {
        let f: Vec<&str> = l.split(',').collect();
        if !row_is_whole(&f) {
            continue;
        }
        let (Ok(load), Ok(seed)) = (f[1].parse::<f64>(), f[3].parse::<u64>()) else {
            continue;
        };
        let k = run_key(load, seed);
        if by_key.get(&k).is_some_and(|m| agrees(&f, m)) && done.insert(k) {
            kept_rows.push(*l);
        }
    }
    let kept_masses: Vec<&str> = mass_lines
        .iter()
        .filter(|m| done.contains(&run_key(m.load, m.seed)))
        .map(|m| m.line)
        .collect();
    let dropped = kept_rows.len() != file.rows.len() || kept_masses.len() != file.masses.len();
    if (!csv_text.is_empty() || !masses_text.is_empty()) && (dropped || !file.clean) {
        let lines = |first: Option<&str>, rest: &[&str]| {
            let mut s = String::new();
            for l in first.iter().chain(rest) {
                s.push_str(l);
                s.push('\n');
            }
            s
        };
        write_atomic(csv, lines(Some(&header), &kept_rows).as_bytes())
            .map_err(|e| format!("{}: {e}", csv.display()))?;
        write_atomic(&masses, lines(None, &kept_masses).as_bytes())
            .map_err(|e| format!("{}: {e}", masses.display()))?;
    }
    Ok(done)
}

/// One run as read back from a sweep CSV (masses relative to the total mass).
#[derive(Clone, Debug)]
pub struct SweepRun {
    pub kind: String,
    pub load: f64,
    pub seed: u64,
    pub n_nodes: usize,
    pub m_max: f64,
    pub mbar: f64,
    pub n_fragments: f64,
    pub stop_reason: String,
    pub damping: f64,
    /// CPU seconds of the run (NaN if the CSV has no cpu_s column).
    pub cpu_s: f64,
    /// The crack diagnostics (NaN where the CSV predates them).
    pub cracks: CrackColumns,
    /// Fragment masses over M_tot, largest first (empty if the masses file is missing).
    pub masses: Vec<f64>,
    /// The CSV line as read.
    pub line: String,
}

impl SweepRun {
    /// The run a sweep file's row and masses line of `s` read back as (the same numbers
    /// [`read_runs`] gives), for runs that have a summary but no sweep file: a server's sweep.
    /// `load` is the swept value.
    pub fn of_summary(kind: LoadKind, load: f64, s: &RunSummary) -> SweepRun {
        let m_tot: f64 = s.fragment_masses.iter().sum();
        let mut masses: Vec<f64> = s
            .fragment_masses
            .iter()
            .map(|m| if m_tot > 0.0 { m / m_tot } else { *m })
            .collect();
        masses.sort_by(|a, b| b.total_cmp(a));
        SweepRun {
            kind: kind.name().to_string(),
            load,
            seed: s.config.seed,
            n_nodes: s.n_nodes,
            m_max: s.m_max_over_m_tot,
            mbar: if m_tot > 0.0 { s.mbar / m_tot } else { 0.0 },
            n_fragments: s.n_fragments as f64,
            stop_reason: stop_name(s.stop_reason).to_string(),
            damping: s.config.damping,
            cpu_s: f64::NAN,
            cracks: CrackColumns {
                broken_fraction: s.cracks.broken_fraction,
                boundary_fraction: s.cracks.boundary_fraction,
                clusters: s.cracks.clusters as f64,
                time_to_half: s.cracks.time_to_half.unwrap_or(f64::NAN),
                time_to_90: s.cracks.time_to_90.unwrap_or(f64::NAN),
            },
            masses,
            line: csv_row(kind, load, s, s.wall_s, f64::NAN),
        }
    }
}

/// A run's crack diagnostics as the sweep file holds them (see sim-core's `CrackStats`).
#[derive(Clone, Copy, Debug)]
pub struct CrackColumns {
    pub broken_fraction: f64,
    pub boundary_fraction: f64,
    pub clusters: f64,
    /// Time from the first break to half and to 90 % of all breaks (R/c; NaN without breaks).
    pub time_to_half: f64,
    pub time_to_90: f64,
}

impl CrackColumns {
    /// A run without crack diagnostics (one not read from a sweep file of this build).
    pub const MISSING: CrackColumns = CrackColumns {
        broken_fraction: f64::NAN,
        boundary_fraction: f64::NAN,
        clusters: f64::NAN,
        time_to_half: f64::NAN,
        time_to_90: f64::NAN,
    };
}

/// The runs read from sweep CSVs.
pub struct SweepRuns {
    /// Sorted by kind, N, load, seed.
    pub runs: Vec<SweepRun>,
    /// The header of the first file.
    pub header: String,
    /// Runs that were in more than one file, left out.
    pub duplicates: usize,
    /// Inputs whose settings could not be checked (no sweep record).
    pub warnings: Vec<String>,
}

/// Refuses inputs whose records differ from the first record of the same kind in a setting
/// other than the node count (datasets are grouped by N); inputs without a record are taken
/// with a warning.
fn check_records(paths: &[PathBuf]) -> Result<Vec<String>, String> {
    let mut first: Vec<(&Path, SweepRecord)> = Vec::new();
    let mut warnings = Vec::new();
    for p in paths {
        let Some(rec) = SweepRecord::read(p)? else {
            warnings.push(format!(
                "{}: no sweep record (written before records): its settings are not checked against the other inputs",
                p.display()
            ));
            continue;
        };
        match first.iter().find(|(_, r)| r.kind == rec.kind) {
            Some((q, r)) => {
                let diffs = r.differences(&rec, &["nodes"]);
                if !diffs.is_empty() {
                    let (a, b) = (q.display().to_string(), p.display().to_string());
                    return Err(format!(
                        "{b} and {a} are sweeps with different settings, refusing to merge them: {}",
                        describe(&diffs, &a, &b)
                    ));
                }
            }
            None => first.push((p, rec)),
        }
    }
    Ok(warnings)
}

/// Reads and merges sweep CSVs (and their `.masses.jsonl` companions). Duplicate runs (same
/// kind, N, load, seed) are kept once. Columns are found by name (a CSV without `cpu_s` is
/// read too). Inputs of one kind must share their settings but for N ([`check_records`]).
pub fn read_runs(paths: &[PathBuf]) -> Result<SweepRuns, String> {
    let mut out = SweepRuns {
        runs: Vec::new(),
        header: String::new(),
        duplicates: 0,
        warnings: check_records(paths)?,
    };
    let mut seen = HashSet::new();
    for p in paths {
        let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
        let masses_text = std::fs::read_to_string(masses_path(p)).unwrap_or_default();
        let file = SweepFile::parse(&text, &masses_text);
        let header = file
            .header
            .ok_or_else(|| format!("{}: empty", p.display()))?;
        if out.header.is_empty() {
            out.header = header.to_string();
        }
        let cols: Vec<&str> = header.split(',').collect();
        let col = |name: &str| {
            cols.iter()
                .position(|c| *c == name)
                .ok_or_else(|| format!("{}: no column `{name}`", p.display()))
        };
        let (c_kind, c_load, c_seed, c_nodes) =
            (col("kind")?, col("load")?, col("seed")?, col("n_nodes")?);
        let (c_m_max, c_mbar, c_fragments) = (
            col("m_max_over_m_tot")?,
            col("mbar_over_m_tot")?,
            col("n_fragments")?,
        );
        let (c_stop, c_damping) = (col("stop_reason")?, col("damping")?);
        let optional = |name: &str| cols.iter().position(|c| *c == name);
        let c_cpu = optional("cpu_s");
        let c_cracks = [
            "broken_fraction",
            "boundary_fraction",
            "crack_clusters",
            "time_to_half",
            "time_to_90",
        ]
        .map(optional);
        // Masses over M_tot, largest first, keyed by (load bits, seed, n_nodes).
        let mut masses: BTreeMap<(u64, u64, usize), Vec<f64>> = BTreeMap::new();
        for m in &file.masses {
            let mut v = m.masses.clone();
            let tot: f64 = v.iter().sum();
            if tot > 0.0 {
                v.iter_mut().for_each(|x| *x /= tot);
            }
            v.sort_by(|a, b| b.total_cmp(a));
            masses.insert((m.load.to_bits(), m.seed, m.n_nodes), v);
        }
        for l in file.rows {
            let f: Vec<&str> = l.split(',').collect();
            if f.len() != cols.len() {
                continue;
            }
            let num = |i: usize| f[i].parse::<f64>().unwrap_or(f64::NAN);
            let crack = |k: usize| c_cracks[k].map_or(f64::NAN, num);
            let load = num(c_load);
            let Ok(seed) = f[c_seed].parse::<u64>() else {
                continue;
            };
            let n_nodes = f[c_nodes].parse::<usize>().unwrap_or(0);
            if !seen.insert((f[c_kind].to_string(), n_nodes, load.to_bits(), seed)) {
                out.duplicates += 1;
                continue;
            }
            out.runs.push(SweepRun {
                kind: f[c_kind].to_string(),
                load,
                seed,
                n_nodes,
                m_max: num(c_m_max),
                mbar: num(c_mbar),
                n_fragments: num(c_fragments),
                stop_reason: f[c_stop].to_string(),
                damping: num(c_damping),
                cpu_s: c_cpu.map_or(f64::NAN, num),
                cracks: CrackColumns {
                    broken_fraction: crack(0),
                    boundary_fraction: crack(1),
                    clusters: crack(2),
                    time_to_half: crack(3),
                    time_to_90: crack(4),
                },
                masses: masses
                    .remove(&(load.to_bits(), seed, n_nodes))
                    .unwrap_or_default(),
                line: l.to_string(),
            });
        }
    }
    out.runs.sort_by(|a, b| {
        (a.kind.as_str(), a.n_nodes, a.load, a.seed)
            .partial_cmp(&(b.kind.as_str(), b.n_nodes, b.load, b.seed))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torn_lines_and_orphans_are_not_part_of_the_file() {
        let csv = "h\nr1\nr2\nr3-torn";
        let masses = "{\"load\": 1, \"seed\": 2, \"masses\": [3]}\nnot json\n{\"load\": 1";
        let f = SweepFile::parse(csv, masses);
        assert_eq!((f.header, f.rows), (Some("h"), vec!["r1", "r2"]));
        assert_eq!(f.masses.len(), 1);
        assert_eq!((f.masses[0].seed, f.masses[0].n_nodes), (2, 0));
        assert!(!f.clean);
        assert!(SweepFile::parse("h\nr1\n", "").clean);
        assert!(SweepFile::parse("", "").header.is_none());
    }
}
