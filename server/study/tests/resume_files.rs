//! Property: whatever an interrupted or damaged sweep left (a CSV and its masses file cut at
//! any byte, bytes garbled, lines given twice, another sweep's header), resuming either
//! refuses the files, untouched, or keeps exactly the runs whose row and masses line are both
//! whole, each byte for byte as written and paired with its own masses: never a garbled row,
//! never one run's row with another's masses.

use proptest::prelude::*;
use shellfrag_study::sweep_file::{masses_path, resume_state, run_key, COLUMNS};
use std::collections::{HashMap, HashSet};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

/// Damaged sweeps per run (each writes and reads two small files: a few seconds).
const CASES: u32 = 600;

/// Bytes a damage writes: none of them can turn a number into another number on its own (a
/// comma can split a mass in two, which the row's fragment count and total mass then give
/// away), so a garbled row or line is one that no writer produced. Not whitespace: in JSON it
/// would cut a mass's last digits off, which only a checksum could tell.
const JUNK: &[&str] = &["#", "x", ",", "\"", "{", "\0", "~", "é", "}", ":", "]"];

/// One run of the sweep: its CSV row and masses line as the sweep writes them.
#[derive(Clone, Debug)]
struct Run {
    key: (u64, u64),
    row: String,
    masses: String,
}

fn run(load_index: u8, seed: u64, masses: Vec<f64>, nodes: u32) -> Run {
    let load = 0.05 * f64::from(load_index) + 0.1;
    let total: f64 = masses.iter().sum();
    let values: Vec<String> = COLUMNS
        .iter()
        .map(|c| match *c {
            "kind" => "impact".into(),
            "load" => format!("{load}"),
            "seed" => seed.to_string(),
            "n_nodes" => nodes.to_string(),
            "n_fragments" => masses.len().to_string(),
            "n_bonds" | "broken_bonds" | "steps" | "crack_clusters" => "17".into(),
            "stop_reason" => "relaxed".into(),
            "m_tot" => format!("{total:e}"),
            "time_to_90" => "NaN".into(),
            _ => "2.5e-1".into(),
        })
        .collect();
    let line = serde_json::json!({"load": load, "seed": seed, "n_nodes": nodes, "masses": masses});
    Run {
        key: run_key(load, seed),
        row: values.join(","),
        masses: line.to_string(),
    }
}

fn runs() -> impl Strategy<Value = Vec<Run>> {
    prop::collection::vec(
        (
            0u8..6,
            0u64..5,
            prop::collection::vec(1e-6..1.0f64, 1..6),
            10u32..5000,
        ),
        1..12,
    )
    .prop_map(|v| {
        let mut seen = HashSet::new();
        v.into_iter()
            .map(|(l, s, m, n)| run(l, s, m, n))
            .filter(|r| seen.insert(r.key))
            .collect()
    })
}

/// What is done to the two files.
#[derive(Clone, Debug)]
enum Damage {
    /// Cut the CSV (or the masses file) after this fraction of its bytes.
    Cut { csv: bool, at: f64 },
    /// Replace these (fraction, junk index) positions of the CSV (or the masses file).
    Garble { csv: bool, at: Vec<(f64, usize)> },
    /// Give this line of the CSV (or the masses file) twice.
    Twice { csv: bool, line: usize },
    /// Start the CSV with another sweep's header (a column less).
    OtherHeader,
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        3 => (any::<bool>(), 0.0..1.0f64).prop_map(|(csv, at)| Damage::Cut { csv, at }),
        3 => (any::<bool>(), prop::collection::vec((0.0..1.0f64, 0..JUNK.len()), 1..4))
            .prop_map(|(csv, at)| Damage::Garble { csv, at }),
        1 => (any::<bool>(), 0usize..12).prop_map(|(csv, line)| Damage::Twice { csv, line }),
        1 => Just(Damage::OtherHeader),
    ]
}

fn apply(text: &mut String, d: &Damage) {
    match d {
        Damage::Cut { at, .. } => {
            let mut n = (text.len() as f64 * at) as usize;
            while !text.is_char_boundary(n) {
                n -= 1;
            }
            text.truncate(n);
        }
        Damage::Garble { at, .. } => {
            for &(f, j) in at {
                let mut n = ((text.len() as f64 * f) as usize).min(text.len().saturating_sub(1));
                while !text.is_char_boundary(n) {
                    n -= 1;
                }
                let len = text[n..].chars().next().map_or(0, char::len_utf8);
                // A newline is not garbled: that would only cut a line in two, a cut's case.
                if &text[n..n + len] != "\n" {
                    text.replace_range(n..n + len, JUNK[j]);
                }
            }
        }
        Damage::Twice { line, .. } => {
            let lines: Vec<&str> = text.split_inclusive('\n').collect();
            if let Some(l) = lines.get(*line % lines.len().max(1)) {
                let l = l.to_string();
                text.push_str(&l);
            }
        }
        Damage::OtherHeader => {
            let other = COLUMNS[..COLUMNS.len() - 1].join(",");
            *text = text.replacen(&COLUMNS.join(","), &other, 1);
        }
    }
}

fn scratch() -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    let d = std::env::temp_dir().join(format!(
        "shellfrag-resume-props-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn lines(text: &str) -> Vec<&str> {
    text.lines().collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: CASES, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn a_damaged_sweep_is_refused_or_kept_run_by_run_never_mixed(runs in runs(), damage in damage()) {
        let dir = scratch();
        let csv = dir.join("sweep.csv");
        let mut csv_text = format!("{}\n", COLUMNS.join(","));
        let mut masses_text = String::new();
        for r in &runs {
            csv_text.push_str(&format!("{}\n", r.row));
            masses_text.push_str(&format!("{}\n", r.masses));
        }
        let on_csv = match &damage {
            Damage::Cut { csv, .. } | Damage::Garble { csv, .. } | Damage::Twice { csv, .. } => *csv,
            Damage::OtherHeader => true,
        };
        apply(if on_csv { &mut csv_text } else { &mut masses_text }, &damage);
        std::fs::write(&csv, &csv_text).unwrap();
        std::fs::write(masses_path(&csv), &masses_text).unwrap();

        let result = resume_state(&csv);
        let csv_after = std::fs::read_to_string(&csv).unwrap();
        let masses_after = std::fs::read_to_string(masses_path(&csv)).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let done = match result {
            Err(_) => {
                prop_assert_eq!(&csv_after, &csv_text, "a refusal left the CSV as it was");
                prop_assert_eq!(&masses_after, &masses_text);
                return Ok(());
            }
            Ok(done) => done,
        };
        prop_assert!(!matches!(damage, Damage::OtherHeader), "another sweep's header was accepted");
        let by_key: HashMap<(u64, u64), &Run> = runs.iter().map(|r| (r.key, r)).collect();
        // Kept: only runs that were written, each by its own row and its own masses line.
        let (csv_lines, masses_lines) = (lines(&csv_after), lines(&masses_after));
        let header = COLUMNS.join(",");
        prop_assert_eq!(csv_lines.first().copied(), Some(header.as_str()));
        prop_assert_eq!(csv_lines.len() - 1, done.len());
        prop_assert_eq!(masses_lines.len(), done.len());
        for k in &done {
            let r = by_key.get(k).ok_or_else(|| TestCaseError::fail("a run that was never written"))?;
            prop_assert!(csv_lines.contains(&r.row.as_str()), "row of {:?} changed", k);
            prop_assert!(masses_lines.contains(&r.masses.as_str()), "masses of {:?} changed", k);
        }
        // Not lost: a run whose row and masses line are both still whole is kept.
        for r in &runs {
            let whole = csv_text.contains(&format!("\n{}\n", r.row))
                && (masses_text.starts_with(&format!("{}\n", r.masses))
                    || masses_text.contains(&format!("\n{}\n", r.masses)));
            prop_assert_eq!(done.contains(&r.key), whole, "run {:?}", r.key);
        }
    }
}
