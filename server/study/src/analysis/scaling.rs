//! tau two ways, and delta under both normalisations of F(m), by Poisson maximum likelihood
//! on the binned fragment counts (method and the argument for which normalisation the scaling
//! form implies: docs/analysis.md).
//!
//! - [`fit_scaling`]: the data collapse, tau and delta together: over the loads of the
//!   collapse, F(m) = Mbar^-delta g(m/Mbar) with the master curve g(x) = A x^-tau exp(-x/x*).
//! - [`fit_cutoff`]: F(m) at one load as a power law times an exponential,
//!   F = A s^-tau exp(-s/s*), s = m / (M_tot/N) in mean node masses, on log bins in s.

use crate::analysis::dataset::{Dataset, Normalisation};
use crate::analysis::options::Options;
use crate::stats::poisson_fit;
use serde::Serialize;

/// The collapse fitted with tau and delta together.
#[derive(Clone, Debug, Serialize)]
pub struct ScalingFit {
    pub normalisation: Normalisation,
    pub tau: f64,
    pub delta: f64,
    /// The master curve's cut-off x* (in m/Mbar; infinite if the fit finds none).
    pub x_star: f64,
    /// Poisson deviance per degree of freedom: the collapse's quality (about 1 if the counts
    /// scatter only as counts do).
    pub deviance_per_dof: f64,
    pub n_bins: usize,
    pub loads: Vec<f64>,
}

/// Fits F(m) Mbar^delta = A x^-tau exp(-x/x*), x = m/Mbar, to the counts of the bins with
/// m >= m_lo at the loads `load_indices` (whose Mbar are `mbars`); at least two loads with
/// different Mbar, else `None`.
pub fn fit_scaling(
    ds: &Dataset,
    load_indices: &[usize],
    weights: &[f64],
    mbars: &[f64],
    opts: &Options,
    norm: Normalisation,
) -> Option<ScalingFit> {
    let m_lo = opts.m_lo_nodes / ds.n_nodes as f64;
    let mut rows = Vec::new();
    let mut used: Vec<(f64, f64)> = Vec::new();
    for (&li, &mbar) in load_indices.iter().zip(mbars) {
        let h = ds.histogram(li, weights);
        let exposure = h.exposure(norm);
        if !(mbar > 0.0 && exposure > 0.0) {
            continue;
        }
        let last = h.counts.iter().rposition(|&c| c > 0.0).unwrap_or(0);
        for bin in 0..=last.min(h.counts.len() - 1) {
            let (lo, hi) = (ds.edges[bin], ds.edges[bin + 1]);
            let centre = (lo * hi).sqrt();
            if centre < m_lo {
                continue;
            }
            let x = centre / mbar;
            let offset = (exposure * (hi - lo)).ln();
            rows.push(([1.0, -x.ln(), -mbar.ln(), -x], offset, h.counts[bin]));
        }
        used.push((ds.loads[li], mbar));
    }
    let distinct = used.iter().any(|u| (u.1 / used[0].1 - 1.0).abs() > 1e-9);
    if used.len() < 2 || !distinct {
        return None;
    }
    let (beta, deviance_per_dof) = poisson_fit(&rows)?;
    Some(ScalingFit {
        normalisation: norm,
        tau: beta[1],
        delta: beta[2],
        x_star: cutoff_scale(beta[3]),
        deviance_per_dof,
        n_bins: rows.len(),
        loads: used.iter().map(|u| u.0).collect(),
    })
}

/// A power law times an exponential fitted to F(m) at one load.
#[derive(Clone, Debug, Serialize)]
pub struct CutoffFit {
    pub load: f64,
    pub tau: f64,
    /// The cut-off mass s* in mean node masses (infinite if the fit finds none).
    pub s_star: f64,
    pub deviance_per_dof: f64,
    /// Bins with at least one fragment.
    pub n_bins: usize,
    /// Fitted range of s (mean node masses): m_lo_nodes to the largest fragment but one.
    pub s_range: (f64, f64),
}

/// Bins per decade of the cut-off fit: fine enough that taking the model at the bin centre
/// does not bias tau where exp(-s/s*) bends (the Poisson likelihood copes with empty bins).
pub const CUTOFF_BINS_PER_DECADE: f64 = 20.0;

/// Fits F = A s^-tau exp(-s/s*) per realization at load index `load_index`, on log bins in
/// s = m N ([`CUTOFF_BINS_PER_DECADE`], the first edge at s = m_lo_nodes), from every
/// fragment but each run's largest; at least 4 bins with fragments, else `None`.
pub fn fit_cutoff(
    ds: &Dataset,
    load_index: usize,
    weights: &[f64],
    opts: &Options,
) -> Option<CutoffFit> {
    let n = ds.n_nodes as f64;
    let s_lo = opts.m_lo_nodes.max(1e-9);
    let mut samples: Vec<(f64, f64)> = Vec::new();
    let mut realizations = 0.0;
    for (seed_index, run) in ds.cell[load_index].iter().enumerate() {
        let (Some(run), weight) = (run, weights[seed_index]) else {
            continue;
        };
        if weight <= 0.0 {
            continue;
        }
        realizations += weight;
        let masses = &ds.runs[*run].masses;
        samples.extend(
            masses
                .iter()
                .skip(1)
                .map(|m| m * n)
                .filter(|&s| s >= s_lo)
                .map(|s| (s, weight)),
        );
    }
    let s_max = samples.iter().map(|s| s.0).fold(0.0, f64::max);
    if samples.is_empty() || realizations <= 0.0 {
        return None;
    }
    let per_decade = CUTOFF_BINS_PER_DECADE;
    let n_bins = ((s_max / s_lo).log10() * per_decade).floor() as usize + 1;
    let edge = |k: usize| s_lo * 10f64.powf(k as f64 / per_decade);
    let mut counts = vec![0.0; n_bins];
    for (s, w) in &samples {
        let k = (((s / s_lo).log10() * per_decade).floor().max(0.0) as usize).min(n_bins - 1);
        counts[k] += w;
    }
    let rows: Vec<([f64; 3], f64, f64)> = (0..n_bins)
        .map(|k| {
            let (lo, hi) = (edge(k), edge(k + 1));
            let centre = (lo * hi).sqrt();
            (
                [1.0, -centre.ln(), -centre],
                (realizations * (hi - lo)).ln(),
                counts[k],
            )
        })
        .collect();
    let filled = counts.iter().filter(|&&c| c > 0.0).count();
    if filled < 4 {
        return None;
    }
    let (beta, deviance_per_dof) = poisson_fit(&rows)?;
    Some(CutoffFit {
        load: ds.loads[load_index],
        tau: beta[1],
        s_star: cutoff_scale(beta[2]),
        deviance_per_dof,
        n_bins: filled,
        s_range: (s_lo, s_max),
    })
}

/// The cut-off scale 1/r of a fitted exponential rate r: infinite (no cut-off seen) for r <= 0.
fn cutoff_scale(rate: f64) -> f64 {
    if rate > 0.0 {
        1.0 / rate
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
#[path = "scaling_tests.rs"]
mod tests;
