//! Writing run results: summary.json, series.csv, fragments.json and figure3.svg, each written
//! atomically (temp file + rename) so that a reader never sees half a file.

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

/// A run's results as its files hold them.
pub struct RunFiles<'a> {
    pub summary: &'a RunSummary,
    pub series: &'a [SeriesRow],
    /// fragments.json text ([`crate::fragments::run_fragments`]).
    pub fragments: &'a [u8],
    /// The Figure 3 picture, SVG text.
    pub figure3: &'a str,
}

/// Writes summary.json, series.csv, fragments.json and figure3.svg into `dir` (created if
/// needed); an error names the file.
pub fn write_run(dir: &Path, run: &RunFiles) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let json = serde_json::to_vec_pretty(run.summary).map_err(std::io::Error::other)?;
    let csv = series_csv(run.series);
    let files: [(&str, &[u8]); 4] = [
        ("summary.json", &json),
        ("series.csv", csv.as_bytes()),
        ("fragments.json", run.fragments),
        ("figure3.svg", run.figure3.as_bytes()),
    ];
    for (name, bytes) in files {
        write_atomic(&dir.join(name), bytes)
            .map_err(|e| std::io::Error::new(e.kind(), format!("{name}: {e}")))?;
    }
    Ok(())
}
