//! Content negotiation on `Accept` (RFC 9110, section 12.5.1), as far as the series route
//! needs it: JSON or CSV.

/// The quality `accept` gives `media` ("type/subtype"): that of the most specific range that
/// matches it (exact, then `type/*`, then `*/*`); 0 when none does, 1 for an absent header.
fn quality(accept: &str, media: &str) -> f64 {
    if accept.trim().is_empty() {
        return 1.0;
    }
    let kind = media.split('/').next().unwrap_or(media);
    let mut best: Option<(u8, f64)> = None;
    for range in accept.split(',') {
        let mut parts = range.split(';').map(str::trim);
        let name = parts.next().unwrap_or("").to_ascii_lowercase();
        let specificity = match name.split_once('/') {
            _ if name == media => 2,
            Some((k, "*")) if k == kind => 1,
            Some(("*", "*")) => 0,
            _ => continue,
        };
        let q = parts
            .filter_map(|p| p.strip_prefix("q="))
            .find_map(|q| q.trim().parse::<f64>().ok())
            .unwrap_or(1.0);
        if best.is_none_or(|(s, _)| specificity > s) {
            best = Some((specificity, q));
        }
    }
    best.map_or(0.0, |(_, q)| q)
}

/// Whether `accept` ranks `text/csv` above `application/json` (on a tie, JSON: the default).
pub fn prefers_csv(accept: &str) -> bool {
    quality(accept, "text/csv") > quality(accept, "application/json")
}

#[cfg(test)]
mod tests {
    use super::prefers_csv;

    #[test]
    fn csv_only_when_ranked_above_json() {
        assert!(prefers_csv("text/csv"));
        assert!(prefers_csv("text/csv, application/json;q=0.5"));
        assert!(prefers_csv("application/json;q=0.5, */*;q=0.9"));
        assert!(prefers_csv("TEXT/CSV;q=0.3"));
        assert!(!prefers_csv(""));
        assert!(!prefers_csv("application/json"));
        assert!(!prefers_csv("*/*"));
        assert!(!prefers_csv("text/csv;q=0.1, */*"));
        assert!(!prefers_csv("text/csv;q=0.5, application/json"));
        // A browser's navigation: no preference, so JSON.
        assert!(!prefers_csv(
            "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8"
        ));
    }
}
