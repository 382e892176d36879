//! Writing run results: summary.json, series.csv and figure3.svg, each written atomically (temp file +
//! rename) so that a reader never sees half a file.

use crate::series::series_csv;
use sim_core::{RunSummary, SeriesRow};
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically; on failure the temporary file is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let tmp = dir.join(format!(
        ".{}.tmp{}",
        path.file_name().and_then(|s| s.to_str()).unwrap_or("out"),
        std::process::id()
    ));
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        // A half-written temporary file would keep a full disk full.
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Writes summary.json, series.csv and the Figure 3 picture (`figure3`, SVG text) into `dir`
/// (created if needed).
pub fn write_run(
    dir: &Path,
    summary: &RunSummary,
    series: &[SeriesRow],
    figure3: &str,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let json = serde_json::to_vec_pretty(summary).map_err(std::io::Error::other)?;
    write_atomic(&dir.join("summary.json"), &json)?;
    write_atomic(&dir.join("series.csv"), series_csv(series).as_bytes())?;
    write_atomic(&dir.join("figure3.svg"), figure3.as_bytes())
}
