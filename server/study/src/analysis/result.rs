//! What the analysis finds for one dataset: the fits with their bootstrap errors and the
//! qualitative checks.

use crate::analysis::critical::CriticalFit;
use crate::analysis::dataset::Curves;
use crate::analysis::mass_distribution::{Collapse, TauFit};
use crate::analysis::scaling::{CutoffFit, ScalingFit};
use serde::Serialize;
use std::collections::BTreeMap;

/// A value with its bootstrap error.
#[derive(Clone, Debug, Serialize)]
pub struct Estimate {
    pub value: f64,
    pub err: f64,
    /// Bootstrap resamples in which it could be computed.
    pub n_boot: usize,
}

/// A named qualitative check.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    pub name: String,
    pub passed: bool,
    pub detail: String,
}

/// Everything found for one dataset.
#[derive(Clone, Debug, Serialize)]
pub struct DatasetResult {
    pub kind: String,
    pub n_nodes: usize,
    pub n_runs: usize,
    pub n_seeds: usize,
    pub diverged: usize,
    pub time_limited: usize,
    pub damping: f64,
    pub curves: Curves,
    pub critical: Option<CriticalFit>,
    pub x_c: Option<Estimate>,
    /// Exponents by name (alpha, beta, gamma_above, gamma_below) with errors.
    pub exponents: BTreeMap<String, Estimate>,
    pub tau: Vec<(TauFit, Estimate)>,
    pub collapse: Option<(Collapse, Estimate)>,
    /// tau and delta fitted together on the collapse, per realization and per fragment.
    pub scaling: Vec<ScalingEstimate>,
    /// tau from a power law times an exponential at each load of F(m).
    pub tau_cutoff: Vec<(CutoffFit, Estimate)>,
    /// tau of the collapse (per fragment) minus tau of the cut-off fit at the first load of
    /// F(m), with the bootstrap error of the difference.
    pub tau_difference: Option<Estimate>,
    /// Loads used for the F(m) figure.
    pub fm_loads: Vec<usize>,
    pub checks: Vec<Check>,
}

/// A collapse fit with the errors of its two exponents.
#[derive(Clone, Debug, Serialize)]
pub struct ScalingEstimate {
    pub fit: ScalingFit,
    pub tau: Estimate,
    pub delta: Estimate,
}
