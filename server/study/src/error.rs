//! Why a study failed.

use shellfrag_files::config::ConfigLoadError;
use std::path::Path;

/// A failure of a sweep, an analysis or a reproduction.
#[derive(Debug)]
pub enum StudyError {
    /// The spec or its input is not usable (no runs, a bad window, ...).
    Input(String),
    /// The configuration of a run was refused.
    Config(ConfigLoadError),
    /// Reading or writing a file failed, or a run could not be carried out.
    Failure(String),
}

impl StudyError {
    /// A failed file operation on `path`.
    pub fn io(path: &Path, e: std::io::Error) -> StudyError {
        StudyError::Failure(format!("{}: {e}", path.display()))
    }

    /// Whether the input is at fault (the CLI's exit code 2) rather than the run.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, StudyError::Input(_) | StudyError::Config(_))
    }
}

impl From<ConfigLoadError> for StudyError {
    fn from(e: ConfigLoadError) -> StudyError {
        StudyError::Config(e)
    }
}

impl std::fmt::Display for StudyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StudyError::Input(m) | StudyError::Failure(m) => f.write_str(m),
            StudyError::Config(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for StudyError {}
