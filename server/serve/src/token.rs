//! The access token of `--token`: what a valid one looks like, and its comparison in constant
//! time (a byte-by-byte early exit would let a client find it one character at a time from the
//! answer times).

use crate::error::ServeError;
use subtle::ConstantTimeEq;

/// Shortest token accepted: 16 characters leave nothing to guess by trying.
pub const MIN_TOKEN_LEN: usize = 16;
/// Longest token accepted.
pub const MAX_TOKEN_LEN: usize = 4096;

/// The secret a client must show. Its `Debug` never prints it.
#[derive(Clone, PartialEq, Eq)]
pub struct AccessToken(String);

impl std::fmt::Debug for AccessToken {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("AccessToken(<secret>)")
    }
}

impl AccessToken {
    /// A token from a file's or a variable's text (surrounding whitespace and the final newline
    /// of a file are not part of it). `source` names the flag or variable in the error.
    pub fn parse(text: &str, source: &'static str) -> Result<AccessToken, ServeError> {
        let t = text.trim();
        let bad = |message: String| {
            Err(ServeError::Setting {
                flag: source,
                message,
            })
        };
        if t.len() < MIN_TOKEN_LEN || t.len() > MAX_TOKEN_LEN {
            return bad(format!(
                "the token must be {MIN_TOKEN_LEN} to {MAX_TOKEN_LEN} characters long (it has {})",
                t.len()
            ));
        }
        if !t.bytes().all(is_cookie_octet) {
            return bad(
                "the token may hold only visible ASCII characters other than \" , ; \\ \
                 (e.g. the output of `openssl rand -hex 32`)"
                    .into(),
            );
        }
        Ok(AccessToken(t.to_string()))
    }

    /// Reads the token from the file of `--token`.
    pub fn from_file(path: &std::path::Path) -> Result<AccessToken, ServeError> {
        let text = std::fs::read_to_string(path).map_err(|e| ServeError::Setting {
            flag: "--token",
            message: format!("cannot read {}: {e}", path.display()),
        })?;
        AccessToken::parse(&text, "--token")
    }

    /// Whether `offered` is the token, in time independent of where the two differ.
    pub fn matches(&self, offered: &[u8]) -> bool {
        self.0.as_bytes().ct_eq(offered).into()
    }

    /// The token's text, for the session cookie.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// The characters a cookie value may hold unquoted (RFC 6265 `cookie-octet`), so the token
/// can be the page's cookie and a header value as it is.
fn is_cookie_octet(b: u8) -> bool {
    matches!(b, 0x21 | 0x23..=0x2B | 0x2D..=0x3A | 0x3C..=0x5B | 0x5D..=0x7E)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_token_is_trimmed_checked_and_compared_whole() {
        let t = AccessToken::parse("0123456789abcdef0123\n", "--token").unwrap();
        assert!(t.matches(b"0123456789abcdef0123"));
        assert!(!t.matches(b"0123456789abcdef012"));
        assert!(!t.matches(b"0123456789abcdef01234"));
        assert!(!t.matches(b"0123456789abcdef0124"));
        assert!(!t.matches(b""));
        assert_eq!(format!("{t:?}"), "AccessToken(<secret>)");
    }

    #[test]
    fn a_short_or_odd_token_is_refused_naming_its_source() {
        let e = AccessToken::parse("short", "SHELLFRAG_TOKEN").unwrap_err();
        assert_eq!(
            e.to_string(),
            "SHELLFRAG_TOKEN: the token must be 16 to 4096 characters long (it has 5)"
        );
        assert!(e.is_bad_input());
        let e = AccessToken::parse("0123456789abcdef;x", "--token").unwrap_err();
        assert!(e
            .to_string()
            .starts_with("--token: the token may hold only"));
        assert!(AccessToken::parse("0123456789 abcdef", "--token").is_err());
        assert!(AccessToken::parse(&"a".repeat(MAX_TOKEN_LEN + 1), "--token").is_err());
    }
}
