//! How the exponents move with the fit window: the whole analysis of a dataset repeated with
//! the upper end of both windows at each of [`WINDOW_ENDS`].

use crate::analysis::bootstrap::analyze_dataset;
use crate::analysis::dataset::{Dataset, Normalisation};
use crate::analysis::options::Options;
use crate::analysis::result::{DatasetResult, Estimate};
use serde::Serialize;
use std::collections::BTreeMap;

/// Upper ends of the fit windows in t = |x - x_c| / x_c.
pub const WINDOW_ENDS: [f64; 4] = [0.1, 0.2, 0.3, 0.5];

/// The exponents of one dataset at one window.
#[derive(Clone, Debug, Serialize)]
pub struct WindowRow {
    /// The windows were (lo, t_max) above and below, lo as in the options.
    pub t_max: f64,
    pub x_c: Option<Estimate>,
    /// alpha, beta, gamma_above, gamma_below, tau_collapse (per fragment), tau_cutoff (first
    /// load of F(m)), delta (collapse spread), where they could be fitted.
    pub exponents: BTreeMap<String, Estimate>,
}

/// The named exponents of a result, as the window table shows them.
pub fn exponents_of(r: &DatasetResult) -> BTreeMap<String, Estimate> {
    let mut out = r.exponents.clone();
    if let Some(s) = r
        .scaling
        .iter()
        .find(|s| s.fit.normalisation == Normalisation::PerFragment)
    {
        out.insert("tau_collapse".into(), s.tau.clone());
    }
    if let Some((_, e)) = r.tau_cutoff.first() {
        out.insert("tau_cutoff".into(), e.clone());
    }
    if let Some((_, e)) = &r.collapse {
        out.insert("delta".into(), e.clone());
    }
    out
}

/// The analysis of `ds` at every window end (with `bootstrap` resamples each).
pub fn window_table(ds: &Dataset, opts: &Options, bootstrap: usize) -> Vec<WindowRow> {
    WINDOW_ENDS
        .iter()
        .map(|&t_max| {
            let o = Options {
                window_above: (opts.window_above.0, t_max),
                window_below: (opts.window_below.0, t_max),
                bootstrap,
                ..opts.clone()
            };
            let r = analyze_dataset(ds, &o);
            WindowRow {
                t_max,
                x_c: r.x_c.clone(),
                exponents: exponents_of(&r),
            }
        })
        .collect()
}
