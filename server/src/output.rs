//! Writing run results: summary.json and series.csv, each written atomically (temp file +
//! rename) so that a reader never sees half a file.

use sim_core::{RunSummary, Scalars, SeriesRow};
use std::io::Write;
use std::path::Path;

/// The columns of series.csv, in order (documented in the README): t, the scalars of
/// [`Scalars::FIELDS`], residual, step.
pub fn series_columns() -> Vec<&'static str> {
    let mut c = vec!["t"];
    c.extend(Scalars::FIELDS.iter().map(|f| f.name));
    c.extend(["residual", "step"]);
    c
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let tmp = dir.join(format!(
        ".{}.tmp{}",
        path.file_name().and_then(|s| s.to_str()).unwrap_or("out"),
        std::process::id()
    ));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

/// series.csv text.
pub fn series_csv(rows: &[SeriesRow]) -> String {
    use std::fmt::Write as _;
    let mut s = series_columns().join(",");
    s.push('\n');
    for r in rows {
        let _ = write!(s, "{:e}", r.t);
        for (f, v) in Scalars::FIELDS.iter().zip(r.scalars.values()) {
            let _ = if f.integer {
                write!(s, ",{v}")
            } else {
                write!(s, ",{v:e}")
            };
        }
        let _ = writeln!(s, ",{:e},{}", r.residual, r.step);
    }
    s
}

/// Writes summary.json and series.csv into `dir` (created if needed).
pub fn write_run(dir: &Path, summary: &RunSummary, series: &[SeriesRow]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let json = serde_json::to_vec_pretty(summary).map_err(std::io::Error::other)?;
    write_atomic(&dir.join("summary.json"), &json)?;
    write_atomic(&dir.join("series.csv"), series_csv(series).as_bytes())
}
