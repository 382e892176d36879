//! The analysis's tunable choices.

use serde::Serialize;

/// Options of the analysis (defaults in docs/analysis.md).
#[derive(Clone, Debug, Serialize)]
pub struct Options {
    /// Fit window in the reduced distance t = |x - x_c| / x_c above x_c.
    pub window_above: (f64, f64),
    /// Same below x_c (impact only).
    pub window_below: (f64, f64),
    /// Logarithmic bins per decade of F(m).
    pub bins_per_decade: usize,
    /// Lower end of the tau fit and of the collapse, in mean node masses M_tot / N.
    pub m_lo_nodes: f64,
    /// Bootstrap resamples over realizations.
    pub bootstrap: usize,
    /// Seed of the bootstrap generator.
    pub seed: u64,
    /// Candidate critical points tried in the search interval.
    pub candidates: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            window_above: (0.02, 0.3),
            window_below: (0.02, 0.3),
            bins_per_decade: 5,
            m_lo_nodes: 2.0,
            bootstrap: 200,
            seed: 12345,
            candidates: 400,
        }
    }
}
