//! Writing run results: summary.json, series.csv, fragments.json, events.json and figure3.svg,
//! each written atomically (temp file + rename) so that a reader never sees half a file.

use crate::events::run_events;
use crate::figure3::run_picture;
use crate::fragments::run_fragments;
use crate::series::series_csv;
use sim_core::{RunSummary, Simulation};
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

/// A run's result files, each serialised once: the bytes written to disk are the bytes the
/// server serves from memory until they are written and streams as the run's last message.
pub struct RunFiles {
    /// summary.json text (pretty JSON of the [`RunSummary`]).
    pub summary: Vec<u8>,
    /// series.csv text.
    pub series: Vec<u8>,
    /// fragments.json text ([`crate::fragments::run_fragments`]).
    pub fragments: Vec<u8>,
    /// events.json text ([`crate::events::run_events`]).
    pub events: Vec<u8>,
    /// The Figure 3 picture, SVG text.
    pub figure3: Vec<u8>,
}

impl RunFiles {
    /// The result files of `sim`, which stopped with `summary`.
    pub fn of(sim: &mut Simulation, summary: &RunSummary) -> serde_json::Result<RunFiles> {
        Ok(RunFiles {
            summary: serde_json::to_vec_pretty(summary)?,
            series: series_csv(sim.series()).into_bytes(),
            fragments: run_fragments(sim),
            events: run_events(sim, summary.natural_units.transit_time),
            figure3: run_picture(sim, summary).into_bytes(),
        })
    }

    /// The files by name, in the order they are written.
    pub fn named(&self) -> [(&'static str, &[u8]); 5] {
        [
            ("summary.json", &self.summary),
            ("series.csv", &self.series),
            ("fragments.json", &self.fragments),
            ("events.json", &self.events),
            ("figure3.svg", &self.figure3),
        ]
    }

    /// The file called `name` (summary.json, series.csv, fragments.json, events.json or
    /// figure3.svg).
    pub fn file(&self, name: &str) -> Option<&[u8]> {
        self.named()
            .into_iter()
            .find_map(|(n, bytes)| (n == name).then_some(bytes))
    }

    /// Writes the files into `dir` (created if needed); an error names the file.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        for (name, bytes) in self.named() {
            write_atomic(&dir.join(name), bytes)
                .map_err(|e| std::io::Error::new(e.kind(), format!("{name}: {e}")))?;
        }
        Ok(())
    }
}
