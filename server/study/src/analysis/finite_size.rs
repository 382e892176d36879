//! Finite-size scaling over the sizes N of one kind, with L = sqrt(N) the linear size in bond
//! lengths (method: docs/analysis.md, "Finite-size scaling"):
//!
//! - [`fit_order_collapse`]: M_max/M_tot = L^(-beta/nu) g((x - x_c) L^(1/nu)), x_c, 1/nu and
//!   beta/nu from the best collapse of the curves of all N;
//! - [`peak_heights`]: the peak of Mbar against the load, in node masses, which grows as
//!   L^(gamma/nu);
//! - [`fit_mass_collapse`]: F(s) at E_c(N), s in node masses, as s^-tau f(s / N^D);
//! - [`local_slopes`]: d ln F / d ln s along F(s), for every N: a plateau is a power law.

use crate::analysis::dataset::Dataset;
use crate::stats::fit_line;
use serde::Serialize;

/// The curve of one size: loads, means and their standard errors.
#[derive(Clone, Debug)]
pub struct SizeCurve {
    pub n_nodes: usize,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub err: Vec<f64>,
}

impl SizeCurve {
    fn linear_size(&self) -> f64 {
        (self.n_nodes as f64).sqrt()
    }
}

/// The collapse of M_max/M_tot over the sizes.
#[derive(Clone, Debug, Serialize)]
pub struct OrderCollapse {
    pub x_c: f64,
    pub nu: f64,
    pub beta_over_nu: f64,
    /// Mean squared distance of a curve's points from the other curves, in combined standard
    /// errors (about 1 for a collapse within the errors).
    pub quality: f64,
    /// The loads used: within this range.
    pub load_range: (f64, f64),
    /// The optimum lies on an edge of the searched grid: the data do not fix the parameters
    /// (two sizes close together cannot), and the values are not estimates.
    pub on_grid_edge: bool,
}

/// The grids searched (wide enough for any transition this model shows).
const INVERSE_NU: (f64, f64, usize) = (0.1, 2.0, 96);
const BETA_OVER_NU: (f64, f64, usize) = (0.0, 0.5, 11);
const X_C_STEPS: usize = 121;

fn grid((lo, hi, n): (f64, f64, usize)) -> impl Iterator<Item = f64> {
    (0..n).map(move |k| lo + (hi - lo) * k as f64 / (n - 1).max(1) as f64)
}

/// Whether a grid value is one of the grid's ends.
fn on_edge(v: f64, (lo, hi): (f64, f64)) -> bool {
    let tolerance = 1e-9 * (hi - lo).abs();
    (v - lo).abs() <= tolerance || (v - hi).abs() <= tolerance
}

/// The curve's value and error at scaled abscissa u by linear interpolation; `None` outside.
fn interpolate(u: &[f64], y: &[f64], e: &[f64], at: f64) -> Option<(f64, f64)> {
    (1..u.len()).find_map(|k| {
        let (a, b) = (u[k - 1], u[k]);
        if at < a.min(b) || at > a.max(b) || a == b {
            return None;
        }
        let w = (at - a) / (b - a);
        Some((
            y[k - 1] + w * (y[k] - y[k - 1]),
            ((1.0 - w) * e[k - 1]).hypot(w * e[k]),
        ))
    })
}

/// Scaled curves: (abscissa, value, error) per size.
type Scaled = (Vec<f64>, Vec<f64>, Vec<f64>);

/// How far each curve's points lie from the other curves, interpolated at the same abscissa:
/// the mean squared distance in combined errors, and how many point pairs it averages over;
/// `None` unless at least half of all possible pairs overlap (a collapse that slides the
/// curves apart until they barely meet would otherwise look perfect).
fn pairwise_quality(scaled: &[Scaled]) -> Option<(f64, usize)> {
    let possible: usize = scaled.iter().map(|c| c.0.len() * (scaled.len() - 1)).sum();
    let (mut sum, mut count) = (0.0, 0usize);
    for (i, (ui, yi, ei)) in scaled.iter().enumerate() {
        for (j, (uj, yj, ej)) in scaled.iter().enumerate() {
            if i == j {
                continue;
            }
            for k in 0..ui.len() {
                if let Some((y, e)) = interpolate(uj, yj, ej, ui[k]) {
                    let var = ei[k].powi(2) + e.powi(2);
                    if var > 0.0 {
                        sum += (yi[k] - y).powi(2) / var;
                        count += 1;
                    }
                }
            }
        }
    }
    (count >= 4 && 2 * count >= possible).then(|| (sum / count as f64, count))
}

/// The order collapse's quality at (x_c, 1/nu, beta/nu).
fn collapse_quality(curves: &[SizeCurve], x_c: f64, inv_nu: f64, b: f64) -> Option<(f64, usize)> {
    let scaled: Vec<Scaled> = curves
        .iter()
        .map(|c| {
            let l = c.linear_size();
            let f = l.powf(b);
            (
                c.x.iter().map(|x| (x - x_c) * l.powf(inv_nu)).collect(),
                c.y.iter().map(|y| y * f).collect(),
                c.err.iter().map(|e| e * f).collect(),
            )
        })
        .collect();
    pairwise_quality(&scaled)
}

/// The best collapse of `curves` (at least two sizes) over loads within `load_range`, x_c
/// searched in its middle half.
pub fn fit_order_collapse(curves: &[SizeCurve], load_range: (f64, f64)) -> Option<OrderCollapse> {
    let inside: Vec<SizeCurve> = curves
        .iter()
        .map(|c| {
            let keep: Vec<usize> = (0..c.x.len())
                .filter(|&k| c.x[k] >= load_range.0 && c.x[k] <= load_range.1)
                .filter(|&k| c.y[k].is_finite() && c.err[k].is_finite())
                .collect();
            SizeCurve {
                n_nodes: c.n_nodes,
                x: keep.iter().map(|&k| c.x[k]).collect(),
                y: keep.iter().map(|&k| c.y[k]).collect(),
                err: keep.iter().map(|&k| c.err[k]).collect(),
            }
        })
        .filter(|c| c.x.len() >= 3)
        .collect();
    if inside.len() < 2 {
        return None;
    }
    let mut best: Option<OrderCollapse> = None;
    let quarter = 0.25 * (load_range.1 - load_range.0);
    let (x_lo, x_hi) = (load_range.0 + quarter, load_range.1 - quarter);
    for x_c in grid((x_lo, x_hi, X_C_STEPS)) {
        for inv_nu in grid(INVERSE_NU) {
            for b in grid(BETA_OVER_NU) {
                let Some((quality, _)) = collapse_quality(&inside, x_c, inv_nu, b) else {
                    continue;
                };
                if best.as_ref().is_none_or(|o| quality < o.quality) {
                    best = Some(OrderCollapse {
                        x_c,
                        nu: 1.0 / inv_nu,
                        beta_over_nu: b,
                        quality,
                        load_range,
                        on_grid_edge: on_edge(x_c, (x_lo, x_hi))
                            || on_edge(inv_nu, (INVERSE_NU.0, INVERSE_NU.1))
                            || on_edge(b, (BETA_OVER_NU.0, BETA_OVER_NU.1)),
                    });
                }
            }
        }
    }
    best
}

/// The peak of Mbar against the load at one size, in node masses (Mbar/M_tot times N).
#[derive(Clone, Debug, Serialize)]
pub struct PeakHeight {
    pub n_nodes: usize,
    pub load: f64,
    pub mbar_nodes: f64,
    pub err: f64,
}

/// The index of the highest finite value (the last of equal ones); `None` if none is finite.
pub fn peak_index(y: &[f64]) -> Option<usize> {
    (0..y.len())
        .filter(|&k| y[k].is_finite())
        .max_by(|&a, &b| y[a].total_cmp(&y[b]))
}

/// Each curve's highest point (the curves of Mbar/M_tot), in node masses.
pub fn peak_heights(curves: &[SizeCurve]) -> Vec<PeakHeight> {
    curves
        .iter()
        .filter_map(|c| {
            let k = peak_index(&c.y)?;
            let n = c.n_nodes as f64;
            Some(PeakHeight {
                n_nodes: c.n_nodes,
                load: c.x[k],
                mbar_nodes: c.y[k] * n,
                err: c.err[k] * n,
            })
        })
        .collect()
}

/// gamma/nu, the slope of ln(peak) against ln L, with its error from the peaks' errors
/// (weighted least squares); `None` with fewer than two sizes.
pub fn gamma_over_nu(peaks: &[PeakHeight]) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64, f64)> = peaks
        .iter()
        .filter(|p| p.mbar_nodes > 0.0)
        .map(|p| {
            let sigma = (p.err / p.mbar_nodes).max(1e-9);
            (0.5 * (p.n_nodes as f64).ln(), p.mbar_nodes.ln(), sigma)
        })
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let w: Vec<f64> = pts.iter().map(|p| p.2.powi(-2)).collect();
    let sw: f64 = w.iter().sum();
    let mx = pts.iter().zip(&w).map(|(p, w)| w * p.0).sum::<f64>() / sw;
    let my = pts.iter().zip(&w).map(|(p, w)| w * p.1).sum::<f64>() / sw;
    let sxx: f64 = pts
        .iter()
        .zip(&w)
        .map(|(p, w)| w * (p.0 - mx).powi(2))
        .sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = pts
        .iter()
        .zip(&w)
        .map(|(p, w)| w * (p.0 - mx) * (p.1 - my))
        .sum();
    Some((sxy / sxx, sxx.powf(-0.5)))
}

/// F(s) of one size at one load: (s in node masses, fragments per node of the shell and per
/// unit s, raw count) for the bins with at least `min_count` fragments and s >= `s_lo`.
#[derive(Clone, Debug, Serialize)]
pub struct SizeDistribution {
    pub n_nodes: usize,
    pub load: f64,
    pub points: Vec<(f64, f64, u64)>,
}

/// F(s) of `ds` at load index `load_index`, each realization counted `weights` times.
pub fn size_distribution(
    ds: &Dataset,
    load_index: usize,
    weights: &[f64],
    (s_lo, min_count): (f64, u64),
) -> SizeDistribution {
    let n = ds.n_nodes as f64;
    SizeDistribution {
        n_nodes: ds.n_nodes,
        load: ds.loads[load_index],
        points: ds
            .mass_density(load_index, weights)
            .into_iter()
            .map(|(m, f, c)| (m * n, f / (n * n), c))
            .filter(|&(s, f, c)| s >= s_lo && f > 0.0 && c >= min_count)
            .collect(),
    }
}

/// The collapse of F(s) over the sizes: s^tau F against s / N^D.
#[derive(Clone, Debug, Serialize)]
pub struct MassCollapse {
    pub tau: f64,
    pub d: f64,
    /// Mean squared distance of log(s^tau F) of a size from the other sizes' curves at the
    /// same s / N^D, in the bins' Poisson errors (about 1 for a collapse within the counts).
    pub quality: f64,
    /// The optimum lies on an edge of the searched grid (tau in 1..2, D in 0.2..1).
    pub on_grid_edge: bool,
}

/// tau and D giving the best collapse of F(s) of the sizes (at least two); D <= 1, as no
/// fragment outgrows the shell.
pub fn fit_mass_collapse(dists: &[SizeDistribution]) -> Option<MassCollapse> {
    if dists.iter().filter(|d| d.points.len() >= 3).count() < 2 {
        return None;
    }
    let mut best: Option<MassCollapse> = None;
    for tau in grid((1.0, 2.0, 101)) {
        for d in grid((0.2, 1.0, 81)) {
            let scaled: Vec<Scaled> = dists
                .iter()
                .map(|dist| {
                    let log_n = (dist.n_nodes as f64).ln();
                    let p = &dist.points;
                    (
                        p.iter().map(|q| q.0.ln() - d * log_n).collect(),
                        p.iter().map(|q| q.1.ln() + tau * q.0.ln()).collect(),
                        p.iter().map(|q| (q.2.max(1) as f64).powf(-0.5)).collect(),
                    )
                })
                .collect();
            let Some((quality, _)) = pairwise_quality(&scaled) else {
                continue;
            };
            if best.as_ref().is_none_or(|b| quality < b.quality) {
                let on_grid_edge = on_edge(tau, (1.0, 2.0)) || on_edge(d, (0.2, 1.0));
                best = Some(MassCollapse {
                    tau,
                    d,
                    quality,
                    on_grid_edge,
                });
            }
        }
    }
    best
}

/// The local slope d ln F / d ln s between neighbouring bins of F(s): (s at the geometric
/// middle, slope, error from the two bins' Poisson counts).
pub fn local_slopes(dist: &SizeDistribution) -> Vec<(f64, f64, f64)> {
    dist.points
        .windows(2)
        .filter_map(|w| {
            let ((s0, f0, c0), (s1, f1, c1)) = (w[0], w[1]);
            let dl = (s1 / s0).ln();
            if !(dl > 0.0 && dl < 1.0) {
                return None;
            }
            let slope = (f1 / f0).ln() / dl;
            let err = (1.0 / c0 as f64 + 1.0 / c1 as f64).sqrt() / dl;
            Some(((s0 * s1).sqrt(), slope, err))
        })
        .collect()
}

/// tau from a straight line through the local slopes' plateau (their weighted mean over
/// s >= s_lo): what F(s) says where the power law holds, if it holds.
pub fn plateau(slopes: &[(f64, f64, f64)], s_range: (f64, f64)) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = slopes
        .iter()
        .filter(|p| p.0 >= s_range.0 && p.0 <= s_range.1 && p.2 > 0.0)
        .map(|p| (p.1, p.2.powi(-2)))
        .collect();
    let sw: f64 = pts.iter().map(|p| p.1).sum();
    (pts.len() >= 2 && sw > 0.0).then(|| {
        let mean = pts.iter().map(|p| p.0 * p.1).sum::<f64>() / sw;
        (-mean, sw.powf(-0.5))
    })
}

/// Whether the local slopes drift with s: the slope of (local slope) against ln s over the
/// plateau range, per decade (0 for a pure power law).
pub fn slope_drift(slopes: &[(f64, f64, f64)], s_range: (f64, f64)) -> Option<f64> {
    let pts: Vec<(f64, f64)> = slopes
        .iter()
        .filter(|p| p.0 >= s_range.0 && p.0 <= s_range.1)
        .map(|p| (p.0.log10(), p.1))
        .collect();
    fit_line(&pts).map(|l| l.slope)
}

#[cfg(test)]
#[path = "finite_size_tests.rs"]
mod tests;
