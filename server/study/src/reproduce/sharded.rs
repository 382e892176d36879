//! The sharded sweeps of a preset: their shard files, what is present of them, and which of
//! their checks count.

use crate::analysis::{Dataset, DatasetResult};
use crate::analyze::AnalysisOutput;
use crate::error::StudyError;
use crate::loads::parse_loads;
use crate::reproduce::presets::{Preset, PresetSweep};
use crate::sweep::Shard;
use std::path::{Path, PathBuf};

/// What the analysis found of one sharded sweep.
#[derive(Clone, Debug)]
pub struct ShardedPart {
    pub sweep: PresetSweep,
    /// The shard files found.
    pub files: Vec<PathBuf>,
    /// Its runs present (diverged ones included).
    pub runs: usize,
    pub expected: usize,
    /// CPU time of its analysed runs.
    pub cpu_s: f64,
}

/// The file of one shard of a sharded sweep.
pub fn shard_csv(dir: &Path, name: &str, shard: Shard) -> PathBuf {
    dir.join(format!(
        "{name}.shard-{}-of-{}.csv",
        shard.index, shard.count
    ))
}

/// The sweep files of a sharded sweep present in `dir`: its shard files, and NAME.csv if the
/// whole sweep was run in one file (sorted, so that the analysis reads them in one order).
fn files_of(dir: &Path, name: &str) -> Result<Vec<PathBuf>, StudyError> {
    let mut out = Vec::new();
    let entries = std::fs::read_dir(dir).map_err(|e| StudyError::io(dir, e))?;
    for e in entries {
        let path = e.map_err(|e| StudyError::io(dir, e))?.path();
        let Some(f) = path.file_name().and_then(|f| f.to_str()) else {
            continue;
        };
        let shard = f
            .strip_prefix(name)
            .and_then(|r| r.strip_prefix(".shard-"))
            .is_some_and(|r| r.ends_with(".csv"));
        if shard || f == format!("{name}.csv") {
            out.push(path);
        }
    }
    out.sort();
    Ok(out)
}

/// The files present in `dir` of each sharded sweep of the preset, in its order.
pub fn sharded_files(p: &Preset, dir: &Path) -> Result<Vec<Vec<PathBuf>>, StudyError> {
    p.sharded.iter().map(|m| files_of(dir, m.name)).collect()
}

/// What the analysis found of each sharded sweep, from the files of [`sharded_files`]: its
/// dataset is the one of its kind and N.
pub fn sharded_parts(
    p: &Preset,
    files: Vec<Vec<PathBuf>>,
    results: &[(Dataset, DatasetResult)],
) -> Result<Vec<ShardedPart>, StudyError> {
    p.sharded
        .iter()
        .zip(files)
        .map(|(m, files)| {
            let ds = results
                .iter()
                .map(|(d, _)| d)
                .find(|d| d.kind == m.kind.name() && d.n_nodes == m.nodes);
            Ok(ShardedPart {
                sweep: m.clone(),
                files,
                runs: ds.map_or(0, |d| d.runs.len() + d.diverged),
                expected: parse_loads(m.loads).map_err(StudyError::Input)?.len()
                    * m.realizations as usize,
                cpu_s: ds.map_or(0.0, Dataset::cpu_s),
            })
        })
        .collect()
}

/// The failed qualitative checks that fail the command: a sharded sweep still missing runs is
/// reported, but its checks do not count.
pub fn failed_checks(out: &AnalysisOutput, sharded: &[ShardedPart]) -> Vec<String> {
    let partial: Vec<(&str, usize)> = sharded
        .iter()
        .filter(|s| s.runs < s.expected)
        .map(|s| (s.sweep.kind.name(), s.sweep.nodes))
        .collect();
    out.failed_checks_except(&partial)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The analysis finds a sharded sweep's shard files (any shard count) and its whole-sweep
    /// file, and nothing else of the directory.
    #[test]
    fn sharded_files_are_the_shards_and_the_whole_sweep() {
        let dir = std::env::temp_dir().join(format!("sf-sharded-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let a = shard_csv(&dir, "impact_N40000", Shard { index: 0, count: 2 });
        let b = shard_csv(&dir, "impact_N40000", Shard { index: 3, count: 4 });
        for f in [
            a.clone(),
            b.clone(),
            dir.join("impact_N40000.csv"),
            dir.join("impact_N40000.shard-0-of-2.masses.jsonl"),
            dir.join("impact_N40000.shard-0-of-2.sweep.json"),
            dir.join("impact_N400000.shard-0-of-2.csv"),
            dir.join("pressure_N40000.shard-0-of-2.csv"),
        ] {
            std::fs::write(f, "").unwrap();
        }
        let found = files_of(&dir, "impact_N40000").unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(a.file_name().unwrap(), "impact_N40000.shard-0-of-2.csv");
        assert_eq!(found, vec![dir.join("impact_N40000.csv"), a, b]);
    }
}
