//! One row of the time series a run keeps (series.csv).

use crate::events::Scalars;
use serde::{Deserialize, Serialize};

/// One row of the time series (series.csv): the scalars at t_n, the energy residual and the
/// step. Serialised flat (t, the scalars, residual, step), the order of series.csv's columns.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeriesRow {
    pub t: f64,
    #[serde(flatten)]
    pub scalars: Scalars,
    pub residual: f64,
    pub step: u64,
}
