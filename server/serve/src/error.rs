//! Why the server could not start or stopped.

/// A failure of `shellfrag serve`.
#[derive(Debug, Clone, PartialEq)]
pub enum ServeError {
    /// A setting is outside its range (named by its command-line flag).
    Setting { flag: &'static str, message: String },
    /// The server could not start (data directory, address, runtime).
    Failure(String),
}

impl ServeError {
    /// Whether the settings are at fault (the CLI's exit code 2) rather than the machine.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, ServeError::Setting { .. })
    }
}

impl std::fmt::Display for ServeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ServeError::Setting { flag, message } => write!(f, "{flag}: {message}"),
            ServeError::Failure(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for ServeError {}
