//! How a sub-command fails: a one-line message and the process exit code.

use shellfrag_files::config::ConfigLoadError;
use shellfrag_serve::ServeError;
use shellfrag_study::StudyError;

/// Exit code for bad input (configuration or arguments).
pub const EXIT_BAD_INPUT: u8 = 2;

/// A failure of a sub-command.
#[derive(Debug)]
pub struct CliError {
    pub message: String,
    pub code: u8,
}

impl CliError {
    pub fn bad_input(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: EXIT_BAD_INPUT,
        }
    }
    pub fn failure(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: 1,
        }
    }
}

impl From<ConfigLoadError> for CliError {
    fn from(e: ConfigLoadError) -> CliError {
        CliError::bad_input(e.to_string())
    }
}

impl From<StudyError> for CliError {
    fn from(e: StudyError) -> CliError {
        match e.is_bad_input() {
            true => CliError::bad_input(e.to_string()),
            false => CliError::failure(e.to_string()),
        }
    }
}

impl From<ServeError> for CliError {
    fn from(e: ServeError) -> CliError {
        match e.is_bad_input() {
            true => CliError::bad_input(e.to_string()),
            false => CliError::failure(e.to_string()),
        }
    }
}
