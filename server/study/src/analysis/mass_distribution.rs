//! The fragment mass distribution F(m): its power-law exponent tau and the data collapse
//! F(m) Mbar^delta against m / Mbar over the loads above x_c.

use crate::analysis::dataset::Dataset;
use crate::analysis::options::Options;
use crate::stats::fit_line;
use serde::Serialize;
use std::collections::{BTreeMap, HashSet};

/// A power-law fit of F(m).
#[derive(Clone, Debug, Serialize)]
pub struct TauFit {
    pub load: f64,
    pub tau: f64,
    pub r2: f64,
    pub n_bins: usize,
    /// Fit range in m / M_tot.
    pub m_range: (f64, f64),
    pub decades: f64,
    pub amplitude: f64,
}

/// Fits F(m) ~ m^-tau between m_lo and max(Mbar, 10 m_lo) on bins with counts.
pub fn fit_tau(
    ds: &Dataset,
    load_index: usize,
    weights: &[f64],
    mbar: f64,
    opts: &Options,
) -> Option<TauFit> {
    let m_lo = opts.m_lo_nodes / ds.n_nodes as f64;
    fit_tau_between(ds, load_index, weights, (m_lo, mbar.max(10.0 * m_lo)))
}

/// Fits F(m) ~ m^-tau on the bins with counts whose centres lie in `m_range` (m / M_tot): the
/// fit of [`fit_tau`] in a window of the caller's choice, e.g. one fixed in node masses for
/// every N.
pub fn fit_tau_between(
    ds: &Dataset,
    load_index: usize,
    weights: &[f64],
    (m_lo, m_hi): (f64, f64),
) -> Option<TauFit> {
    let density = ds.mass_density(load_index, weights);
    let log_points: Vec<(f64, f64)> = density
        .iter()
        .filter(|(m, f, count)| *m >= m_lo && *m <= m_hi && *f > 0.0 && *count > 0)
        .map(|(m, f, _)| (m.ln(), f.ln()))
        .collect();
    if log_points.len() < 3 {
        return None;
    }
    let line = fit_line(&log_points)?;
    let fitted_min = log_points
        .iter()
        .map(|p| p.0)
        .fold(f64::INFINITY, f64::min)
        .exp();
    let fitted_max = log_points
        .iter()
        .map(|p| p.0)
        .fold(f64::NEG_INFINITY, f64::max)
        .exp();
    Some(TauFit {
        load: ds.loads[load_index],
        tau: -line.slope,
        r2: line.r2,
        n_bins: log_points.len(),
        m_range: (m_lo, m_hi),
        decades: (fitted_max / fitted_min).log10(),
        amplitude: line.intercept.exp(),
    })
}

/// The data collapse F(m) Mbar^delta against m / Mbar.
#[derive(Clone, Debug, Serialize)]
pub struct Collapse {
    pub delta: f64,
    /// Mean within-bin variance of log10(F Mbar^delta) at the optimum.
    pub spread: f64,
    pub loads: Vec<f64>,
}

/// Transformed points of the collapse for one load: (m / Mbar, F Mbar^delta).
pub fn collapse_points(
    ds: &Dataset,
    load_index: usize,
    weights: &[f64],
    mbar: f64,
    delta: f64,
    opts: &Options,
) -> Vec<(f64, f64)> {
    let m_lo = opts.m_lo_nodes / ds.n_nodes as f64;
    ds.mass_density(load_index, weights)
        .into_iter()
        .filter(|(m, f, _)| *m >= m_lo && *f > 0.0)
        .map(|(m, f, _)| (m / mbar, f * mbar.powf(delta)))
        .collect()
}

/// A point of the collapse in log10: (load slot, log10 m/Mbar, log10 F, log10 Mbar).
type LogPoint = (usize, f64, f64, f64);

/// Finds delta minimising the spread of the collapsed curves (bins of 0.25 in log10(m/Mbar)
/// holding points of at least two loads).
pub fn fit_collapse(
    ds: &Dataset,
    load_indices: &[usize],
    weights: &[f64],
    mbars: &[f64],
    opts: &Options,
) -> Option<Collapse> {
    if load_indices.len() < 2 {
        return None;
    }
    let m_lo = opts.m_lo_nodes / ds.n_nodes as f64;
    let mut points: Vec<LogPoint> = Vec::new();
    for (slot, (&load_index, &mbar)) in load_indices.iter().zip(mbars).enumerate() {
        if mbar.is_nan() || mbar <= 0.0 {
            continue;
        }
        for (m, f, _) in ds.mass_density(load_index, weights) {
            if m >= m_lo && f > 0.0 {
                points.push((slot, (m / mbar).log10(), f.log10(), mbar.log10()));
            }
        }
    }
    let mut best: Option<(f64, f64)> = None;
    for k in 0..=400 {
        let delta = k as f64 * 0.01;
        if let Some(spread) = collapse_spread(&points, delta) {
            if best.is_none_or(|b| spread < b.1) {
                best = Some((delta, spread));
            }
        }
    }
    let (delta, spread) = best?;
    Some(Collapse {
        delta,
        spread,
        loads: load_indices.iter().map(|&i| ds.loads[i]).collect(),
    })
}

/// Mean within-bin variance of log10(F Mbar^delta) over the bins that hold points of at least
/// two loads; `None` if there is no such bin.
fn collapse_spread(points: &[LogPoint], delta: f64) -> Option<f64> {
    let mut bins: BTreeMap<i64, Vec<(usize, f64)>> = BTreeMap::new();
    for &(slot, log_m, log_f, log_mbar) in points {
        bins.entry((log_m / 0.25).floor() as i64)
            .or_default()
            .push((slot, log_f + delta * log_mbar));
    }
    let (mut squares, mut n) = (0.0, 0usize);
    for bin in bins.values() {
        let slots: HashSet<usize> = bin.iter().map(|p| p.0).collect();
        if slots.len() < 2 {
            continue;
        }
        let mean = bin.iter().map(|p| p.1).sum::<f64>() / bin.len() as f64;
        squares += bin.iter().map(|p| (p.1 - mean).powi(2)).sum::<f64>();
        n += bin.len();
    }
    (n > 0).then(|| squares / n as f64)
}
