//! Writing run results: summary.json and series.csv, each written atomically (temp file +
//! rename) so that a reader never sees half a file.

use sim_core::{RunSummary, SeriesRow};
use std::io::Write;
use std::path::Path;

/// The columns of series.csv, in order (documented in the README).
pub const SERIES_COLUMNS: &[&str] = &[
    "t",
    "kinetic",
    "elastic",
    "work",
    "dissipated",
    "broken_bonds",
    "n_fragments",
    "m_max_over_m_tot",
    "mean_radius",
    "released",
    "residual",
    "step",
];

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
    let mut s = SERIES_COLUMNS.join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&format!(
            "{:e},{:e},{:e},{:e},{:e},{},{},{:e},{:e},{:e},{:e},{}\n",
            r.t,
            r.kinetic,
            r.elastic,
            r.work,
            r.dissipated,
            r.broken_bonds,
            r.n_fragments,
            r.m_max_over_m_tot,
            r.mean_radius,
            r.released,
            r.residual,
            r.step
        ));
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
