//! The tables a bench prints and writes.

use std::io::Write;

/// The tables of a bench: printed as markdown as they are measured (a closed pipe is not an
/// error), and kept as markdown and CSV for `--out` and `--csv`.
#[derive(Default)]
pub struct Report {
    pub markdown: String,
    pub csv_text: String,
}

impl Report {
    pub fn md(&mut self, line: &str) {
        let _ = writeln!(std::io::stdout(), "{line}");
        self.markdown.push_str(line);
        self.markdown.push('\n');
    }
    pub fn csv(&mut self, text: &str) {
        self.csv_text.push_str(text);
    }
}
