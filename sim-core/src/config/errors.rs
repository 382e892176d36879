//! The error a bad config gets (the field, by its dotted path, and what is allowed) and the
//! number format its messages use.

use serde::Serialize;

/// A configuration error: the field (dotted path) and what is allowed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConfigError {
    pub field: String,
    pub message: String,
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}
impl std::error::Error for ConfigError {}

pub(crate) fn err(field: &str, message: String) -> ConfigError {
    ConfigError {
        field: field.to_string(),
        message,
    }
}

/// A number for a message: plain for moderate magnitudes, in exponent form otherwise, so that
/// 1e300 or 1e-320 never print as hundreds of digits.
pub fn format_number(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
