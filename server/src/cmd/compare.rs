//! `shellfrag compare`: the acceptance check of a build that changes a run's numbers, its
//! sweep against a reference sweep of the same settings ([`shellfrag_study::compare`],
//! method: docs/analysis.md).

use crate::error::CliError;
use shellfrag_study::compare::{compare, markdown};
use shellfrag_study::sweep_file::record::{describe, SweepRecord};
use shellfrag_study::sweep_file::{masses_path, read_runs, SweepRun};
use std::path::{Path, PathBuf};

/// Options of this sub-command.
#[derive(clap::Args, Debug, Clone)]
pub struct CompareArgs {
    /// The reference sweep CSV (its `.masses.jsonl` beside it); several files (comma
    /// separated or the flag repeated) are pooled, e.g. two seed ranges of one sweep.
    #[arg(long, required = true, value_delimiter = ',')]
    pub reference: Vec<PathBuf>,
    /// The candidate sweep CSV(s): the same settings, loads and number of realizations, made by
    /// the build under test (other seeds are fine).
    #[arg(long, required = true, value_delimiter = ',')]
    pub candidate: Vec<PathBuf>,
    /// Settings the two sides may differ in (dotted names, comma separated, e.g. dt_fraction):
    /// the check then tests those settings rather than a build.
    #[arg(long, value_delimiter = ',')]
    pub vary: Vec<String>,
    /// Random relabellings per permutation test.
    #[arg(long, default_value_t = 10_000)]
    pub permutations: usize,
    /// Family-wise error rate (Holm).
    #[arg(long, default_value_t = 0.05)]
    pub alpha: f64,
    /// Seed of the relabellings.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// The runs of one side's sweep files (pooled; their records must agree), refusing a file
/// without its masses.
fn runs_of(files: &[PathBuf]) -> Result<Vec<SweepRun>, CliError> {
    for csv in files {
        masses_of(csv)?;
    }
    Ok(read_runs(files).map_err(CliError::bad_input)?.runs)
}

/// Refuses a sweep file whose masses file is missing, naming it (and its compressed copy).
fn masses_of(csv: &Path) -> Result<(), CliError> {
    let masses = masses_path(csv);
    if !masses.exists() {
        let gz = masses.with_extension("jsonl.gz");
        let hint = if gz.exists() {
            format!(" (it is stored compressed: gunzip -k {})", gz.display())
        } else {
            String::new()
        };
        return Err(CliError::bad_input(format!(
            "{}: no {} beside it, the mass distribution cannot be compared{hint}",
            csv.display(),
            masses.display()
        )));
    }
    Ok(())
}

/// The files of one side as one name for the messages.
fn names(files: &[PathBuf]) -> String {
    let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    names.join(" + ")
}

pub fn main(a: CompareArgs) -> Result<(), CliError> {
    if !(a.alpha > 0.0 && a.alpha < 1.0) {
        return Err(CliError::bad_input(format!(
            "--alpha {}: must be in (0, 1)",
            a.alpha
        )));
    }
    if a.permutations < 100 {
        return Err(CliError::bad_input(format!(
            "--permutations {}: at least 100 (the smallest p-value is 1 / (1 + permutations))",
            a.permutations
        )));
    }
    let (r, c) = (names(&a.reference), names(&a.candidate));
    match (
        SweepRecord::read(&a.reference[0]).map_err(CliError::bad_input)?,
        SweepRecord::read(&a.candidate[0]).map_err(CliError::bad_input)?,
    ) {
        (Some(x), Some(y)) => {
            let mut ignore = vec!["model_version"];
            ignore.extend(a.vary.iter().map(String::as_str));
            let diffs = x.differences(&y, &ignore);
            if !diffs.is_empty() {
                return Err(CliError::bad_input(format!(
                    "the sweeps differ in more than the build, comparing them would test the settings: {} (--vary NAME compares them anyway)",
                    describe(&diffs, &r, &c)
                )));
            }
            let version = |v: Option<u32>| v.map_or("none".to_string(), |v| v.to_string());
            eprintln!(
                "model version {} (reference) against {} (candidate)",
                version(x.model_version),
                version(y.model_version)
            );
            let varied = x.differences(&y, &["model_version"]);
            if !varied.is_empty() {
                eprintln!("settings varied: {}", describe(&varied, &r, &c));
            }
        }
        _ => eprintln!("warning: a sweep without a record: its settings are not checked"),
    }
    let (reference, candidate) = (runs_of(&a.reference)?, runs_of(&a.candidate)?);
    let checks = compare(&reference, &candidate, a.permutations, a.seed);
    if checks.is_empty() {
        return Err(CliError::bad_input(format!("{r} and {c} share no load")));
    }
    print!("{}", markdown(&checks, a.alpha));
    let differ = checks.iter().filter(|k| k.p_holm < a.alpha).count();
    if differ > 0 {
        return Err(CliError::failure(format!(
            "{differ} of {} checks differ at a family-wise error rate of {} (Holm); a chance failure is rerun with new seeds",
            checks.len(),
            a.alpha
        )));
    }
    eprintln!(
        "all {} checks agree at a family-wise error rate of {} (Holm)",
        checks.len(),
        a.alpha
    );
    Ok(())
}
