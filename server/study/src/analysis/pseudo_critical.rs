//! Pseudo-critical loads per size and their drift with L = sqrt(N) (method: docs/analysis.md,
//! "Pseudo-critical points and the shift exponent"). Where one x_c for all sizes cannot collapse
//! the curves because the transition moves with N, each size's own transition point is measured
//! and its drift fitted as x_p(L) = x_inf + a L^(-1/nu):
//!
//! - [`size_points`]: from one size's averages, x_half (the mean M_max/M_tot crosses 1/2),
//!   x_peak (the peak of Mbar), x_var (the peak of the variance of M_max/M_tot over the
//!   realizations) and the width between the 0.75 and 0.25 crossings;
//! - [`fit_shift`]: x_inf, a and 1/nu of one kind of point over the sizes;
//! - [`fit_width`]: w(L) = b L^(-1/nu), a straight line in log-log, an independent 1/nu;
//! - [`pseudo_critical`]: all of it with bootstrap errors over each size's realizations.

use crate::analysis::bootstrap::estimate;
use crate::analysis::dataset::{Curves, Dataset};
use crate::analysis::finite_size::peak_index;
use crate::analysis::result::Estimate;
use crate::stats::{least_squares, SplitMix};
use serde::Serialize;

/// x_half is where the mean M_max/M_tot falls through this level.
const HALF: f64 = 0.5;
/// The width is the load between the falls through these two levels.
const WIDTH_LEVELS: (f64, f64) = (0.75, 0.25);
/// The scan of 1/nu in the shift fit: from, to, values (steps of 0.002).
const INVERSE_NU_SCAN: (f64, f64, usize) = (0.1, 3.0, 1451);
/// Fewest sizes a fit is made from: three parameters need three points, and the width's line
/// through two points would have no check at all.
pub const MIN_FIT_SIZES: usize = 3;

/// The kinds of pseudo-critical point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PointKind {
    XHalf,
    XPeak,
    XVar,
}

/// Every kind, in the order they are reported.
pub const POINT_KINDS: [PointKind; 3] = [PointKind::XHalf, PointKind::XPeak, PointKind::XVar];

impl PointKind {
    /// Its name in analysis.json.
    pub fn name(self) -> &'static str {
        match self {
            PointKind::XHalf => "x_half",
            PointKind::XPeak => "x_peak",
            PointKind::XVar => "x_var",
        }
    }
}

/// One size's pseudo-critical loads and width from one set of averages (`None`: not found).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SizePoints {
    pub x_half: Option<f64>,
    /// How often the mean crosses 1/2 between neighbouring loads, either way.
    pub half_crossings: usize,
    pub x_peak: Option<f64>,
    pub x_var: Option<f64>,
    pub width: Option<f64>,
}

/// A quantity of [`SizePoints`] that gets an error and may get a fit.
#[derive(Clone, Copy, Debug)]
enum Quantity {
    Point(PointKind),
    Width,
}

impl SizePoints {
    fn get(&self, q: Quantity) -> Option<f64> {
        match q {
            Quantity::Point(PointKind::XHalf) => self.x_half,
            Quantity::Point(PointKind::XPeak) => self.x_peak,
            Quantity::Point(PointKind::XVar) => self.x_var,
            Quantity::Width => self.width,
        }
    }
}

/// The load where `y` (against the loads `x`) first falls through `level`, linearly
/// interpolated between the two loads that bracket it.
fn falling_crossing(x: &[f64], y: &[f64], level: f64) -> Option<f64> {
    (1..x.len()).find_map(|k| {
        let (y0, y1) = (y[k - 1], y[k]);
        (y0 >= level && y1 < level).then(|| x[k - 1] + (y0 - level) / (y0 - y1) * (x[k] - x[k - 1]))
    })
}

/// The vertex of the parabola through the peak `k` of `y` and its two neighbours in load (for
/// a peak that is the highest of the three it lies within half a grid step of x[k]); `None`
/// for a peak at either end of the grid, which is not bracketed.
fn sub_grid_peak(x: &[f64], y: &[f64], k: usize) -> Option<f64> {
    if k == 0 || k + 1 >= x.len() {
        return None;
    }
    let (h0, h2) = (x[k - 1] - x[k], x[k + 1] - x[k]);
    let (s0, s2) = ((y[k - 1] - y[k]) / h0, (y[k + 1] - y[k]) / h2);
    // y - y[k] = b h + c h^2 through the three points.
    let c = (s0 - s2) / (h0 - h2);
    let b = s0 - c * h0;
    if c >= 0.0 || !c.is_finite() {
        return Some(x[k]);
    }
    Some(x[k] + (-b / (2.0 * c)).clamp(h0, h2))
}

/// The finite points (load, value) of one averaged quantity.
fn finite(x: &[f64], values: impl Iterator<Item = f64>) -> (Vec<f64>, Vec<f64>) {
    x.iter()
        .copied()
        .zip(values)
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .unzip()
}

/// The sub-grid location of the highest finite value.
fn peak_load(x: &[f64], values: impl Iterator<Item = f64>) -> Option<f64> {
    let (x, y) = finite(x, values);
    sub_grid_peak(&x, &y, peak_index(&y)?)
}

/// The pseudo-critical loads and the width of one size's averages `c`.
pub fn size_points(c: &Curves) -> SizePoints {
    let (x, m) = finite(&c.loads, c.m_max.iter().map(|p| p.0));
    let half_crossings = m
        .windows(2)
        .filter(|w| (w[0] >= HALF) != (w[1] >= HALF))
        .count();
    let upper = falling_crossing(&x, &m, WIDTH_LEVELS.0);
    let lower = falling_crossing(&x, &m, WIDTH_LEVELS.1);
    // The variance over realizations, from the standard error of the mean and their number.
    let variance = c
        .m_max
        .iter()
        .zip(&c.realizations)
        .map(|(p, n)| p.1 * p.1 * n);
    SizePoints {
        x_half: falling_crossing(&x, &m, HALF),
        half_crossings,
        x_peak: peak_load(&c.loads, c.mbar.iter().map(|p| p.0)),
        x_var: peak_load(&c.loads, variance),
        width: upper.zip(lower).map(|(u, l)| l - u).filter(|w| *w > 0.0),
    }
}

/// x_p(L) = x_inf + a L^(-1/nu) at its best.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shift {
    pub x_inf: f64,
    pub amplitude: f64,
    pub inverse_nu: f64,
    pub chi2: f64,
    /// 1/nu is an end of its scan: the data do not fix it.
    pub on_grid_edge: bool,
}

/// Whether rows (L, value, error) can enter a fit: enough of them, every error positive.
fn fittable(points: &[(f64, f64, f64)]) -> bool {
    points.len() >= MIN_FIT_SIZES
        && points
            .iter()
            .all(|p| p.0 > 0.0 && p.1.is_finite() && p.2.is_finite() && p.2 > 0.0)
}

/// The weighted least-squares fit of x_p(L) = x_inf + a L^(-1/nu) to rows (L, x_p, error):
/// 1/nu scanned over 0.1..3 in steps of 0.002, x_inf and a linear at each.
pub fn fit_shift(points: &[(f64, f64, f64)]) -> Option<Shift> {
    if !fittable(points) {
        return None;
    }
    let (lo, hi, n) = INVERSE_NU_SCAN;
    let mut best: Option<Shift> = None;
    for step in 0..n {
        let s = lo + (hi - lo) * step as f64 / (n - 1) as f64;
        let rows: Vec<([f64; 2], f64, f64)> = points
            .iter()
            .map(|&(l, x, e)| ([1.0, l.powf(-s)], x, e.powi(-2)))
            .collect();
        let Some([x_inf, a]) = least_squares(&rows) else {
            continue;
        };
        let chi2: f64 = points
            .iter()
            .map(|&(l, x, e)| ((x - x_inf - a * l.powf(-s)) / e).powi(2))
            .sum();
        if best.is_none_or(|b| chi2 < b.chi2) {
            best = Some(Shift {
                x_inf,
                amplitude: a,
                inverse_nu: s,
                chi2,
                on_grid_edge: step == 0 || step == n - 1,
            });
        }
    }
    best
}

/// w(L) = b L^(-1/nu) at its best.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Width {
    pub amplitude: f64,
    pub inverse_nu: f64,
    pub chi2: f64,
}

/// The weighted line ln w = ln b - (1/nu) ln L through rows (L, w, error of w).
pub fn fit_width(points: &[(f64, f64, f64)]) -> Option<Width> {
    if !fittable(points) || points.iter().any(|p| p.1 <= 0.0) {
        return None;
    }
    let rows: Vec<([f64; 2], f64, f64)> = points
        .iter()
        .map(|&(l, w, e)| ([1.0, l.ln()], w.ln(), (w / e).powi(2)))
        .collect();
    let [ln_b, slope] = least_squares(&rows)?;
    let chi2 = rows
        .iter()
        .map(|(z, y, weight)| weight * (y - ln_b - slope * z[1]).powi(2))
        .sum();
    Some(Width {
        amplitude: ln_b.exp(),
        inverse_nu: -slope,
        chi2,
    })
}

/// One size's pseudo-critical loads and width with their bootstrap errors.
#[derive(Clone, Debug, Serialize)]
pub struct SizePseudoCritical {
    pub n_nodes: usize,
    /// L = sqrt(N).
    pub linear_size: f64,
    /// The load where the mean M_max/M_tot first falls through 1/2 (linear between the loads
    /// that bracket it); `None` if it never does.
    pub x_half: Option<Estimate>,
    /// How often the mean crosses 1/2 between neighbouring loads (1 for a clean fall; more:
    /// the mean is noisy there and x_half is the first fall).
    pub half_crossings: usize,
    /// The load of the peak of Mbar, sub-grid (parabola through the peak and its neighbours);
    /// `None` if the peak is the first or last load.
    pub x_peak: Option<Estimate>,
    /// The load of the peak of the variance of M_max/M_tot over the realizations, same rule.
    pub x_var: Option<Estimate>,
    /// The load from the mean's fall through 0.75 to its fall through 0.25.
    pub width: Option<Estimate>,
}

impl SizePseudoCritical {
    /// The point of one kind.
    pub fn point(&self, kind: PointKind) -> Option<&Estimate> {
        match kind {
            PointKind::XHalf => self.x_half.as_ref(),
            PointKind::XPeak => self.x_peak.as_ref(),
            PointKind::XVar => self.x_var.as_ref(),
        }
    }
}

/// A shift fit x_p(L) = x_inf + a L^(-1/nu) of one kind of point, with bootstrap errors.
#[derive(Clone, Debug, Serialize)]
pub struct ShiftFit {
    pub point: PointKind,
    /// The sizes whose points it fits.
    pub sizes: Vec<usize>,
    pub x_inf: Estimate,
    pub amplitude: Estimate,
    pub inverse_nu: Estimate,
    /// Chi-squared in the points' bootstrap errors, on `dof` = sizes - 3 degrees of freedom
    /// (0 with three sizes: the curve passes through the points).
    pub chi2: f64,
    pub dof: usize,
    /// 1/nu sits on a bound of its scan (0.1 or 3): the drift does not fix it, and the values
    /// are not estimates.
    pub on_grid_edge: bool,
    /// Bootstrap replicas whose fit sits on a bound of the scan.
    pub replicas_on_grid_edge: usize,
}

/// The width fit w(L) = b L^(-1/nu), with bootstrap errors.
#[derive(Clone, Debug, Serialize)]
pub struct WidthFit {
    pub sizes: Vec<usize>,
    pub amplitude: Estimate,
    pub inverse_nu: Estimate,
    /// Chi-squared of the log-log line in the widths' bootstrap errors, on sizes - 2 degrees
    /// of freedom.
    pub chi2: f64,
    pub dof: usize,
}

/// The pseudo-critical points of every size and the fits of their drift.
#[derive(Clone, Debug, Serialize)]
pub struct PseudoCritical {
    /// Bootstrap resamples of each size's realizations.
    pub bootstrap: usize,
    pub points: Vec<SizePseudoCritical>,
    /// One per kind of point found at three or more sizes (with two sizes: none).
    pub shift_fits: Vec<ShiftFit>,
    pub width_fit: Option<WidthFit>,
}

/// One quantity across the sizes: its base values with their bootstrap errors.
struct Measured<'a> {
    linear_sizes: &'a [f64],
    base: &'a [SizePoints],
    replicas: &'a [Vec<SizePoints>],
    quantity: Quantity,
}

impl Measured<'_> {
    fn estimate_at(&self, size: usize) -> Option<Estimate> {
        let value = self.base[size].get(self.quantity)?;
        let resampled: Vec<f64> = self
            .replicas
            .iter()
            .map(|r| r[size].get(self.quantity).unwrap_or(f64::NAN))
            .collect();
        Some(estimate(value, &resampled))
    }

    /// The fit rows (L, value, error) of the sizes with a value and an error.
    fn rows(&self) -> (Vec<usize>, Vec<(f64, f64, f64)>) {
        (0..self.base.len())
            .filter_map(|i| {
                let e = self.estimate_at(i)?;
                (e.err.is_finite() && e.err > 0.0)
                    .then_some((i, (self.linear_sizes[i], e.value, e.err)))
            })
            .unzip()
    }

    /// `fit` on the base rows and again on every replica's values at the same sizes (with the
    /// base errors as weights; `None` where a replica lacks a point).
    fn fit_with_replicas<F>(
        &self,
        fit: impl Fn(&[(f64, f64, f64)]) -> Option<F>,
    ) -> Option<(Vec<usize>, F, Vec<Option<F>>)> {
        let (used, rows) = self.rows();
        let base = fit(&rows)?;
        let resampled = self
            .replicas
            .iter()
            .map(|r| {
                let rows: Option<Vec<(f64, f64, f64)>> = used
                    .iter()
                    .zip(&rows)
                    .map(|(&i, row)| r[i].get(self.quantity).map(|v| (row.0, v, row.2)))
                    .collect();
                fit(&rows?)
            })
            .collect();
        Some((used, base, resampled))
    }
}

/// The values of one field over the replicas (NaN where a replica has no fit).
fn field<F>(replicas: &[Option<F>], get: impl Fn(&F) -> f64) -> Vec<f64> {
    replicas
        .iter()
        .map(|r| r.as_ref().map_or(f64::NAN, &get))
        .collect()
}

/// The pseudo-critical analysis of the sizes `sizes` (each a dataset and its averages over all
/// its realizations): `rounds` bootstrap resamples of each size's realizations (seeds, as the
/// rest of the analysis resamples them), generator seeded by `seed`.
pub fn pseudo_critical(sizes: &[(&Dataset, &Curves)], rounds: usize, seed: u64) -> PseudoCritical {
    let base: Vec<SizePoints> = sizes.iter().map(|p| size_points(p.1)).collect();
    let mut rng = SplitMix(seed ^ 0x5E1F7);
    let replicas: Vec<Vec<SizePoints>> = (0..rounds)
        .map(|_| {
            sizes
                .iter()
                .map(|p| size_points(&p.0.curves(&rng.resample_weights(p.0.seeds.len()))))
                .collect()
        })
        .collect();
    let linear_sizes: Vec<f64> = sizes.iter().map(|p| (p.0.n_nodes as f64).sqrt()).collect();
    let measured = |quantity: Quantity| Measured {
        linear_sizes: &linear_sizes,
        base: &base,
        replicas: &replicas,
        quantity,
    };
    let point = |kind: PointKind| measured(Quantity::Point(kind));
    let width = measured(Quantity::Width);
    let points = (0..sizes.len())
        .map(|i| SizePseudoCritical {
            n_nodes: sizes[i].0.n_nodes,
            linear_size: linear_sizes[i],
            x_half: point(PointKind::XHalf).estimate_at(i),
            half_crossings: base[i].half_crossings,
            x_peak: point(PointKind::XPeak).estimate_at(i),
            x_var: point(PointKind::XVar).estimate_at(i),
            width: width.estimate_at(i),
        })
        .collect();
    let n_of =
        |used: &[usize]| -> Vec<usize> { used.iter().map(|&i| sizes[i].0.n_nodes).collect() };
    let shift_fits = POINT_KINDS
        .iter()
        .filter_map(|&kind| {
            let (used, fit, replicas) = point(kind).fit_with_replicas(fit_shift)?;
            Some(ShiftFit {
                point: kind,
                sizes: n_of(&used),
                x_inf: estimate(fit.x_inf, &field(&replicas, |f| f.x_inf)),
                amplitude: estimate(fit.amplitude, &field(&replicas, |f| f.amplitude)),
                inverse_nu: estimate(fit.inverse_nu, &field(&replicas, |f| f.inverse_nu)),
                chi2: fit.chi2,
                dof: used.len() - 3,
                on_grid_edge: fit.on_grid_edge,
                replicas_on_grid_edge: replicas.iter().flatten().filter(|f| f.on_grid_edge).count(),
            })
        })
        .collect();
    let width_fit = width
        .fit_with_replicas(fit_width)
        .map(|(used, fit, replicas)| WidthFit {
            sizes: n_of(&used),
            amplitude: estimate(fit.amplitude, &field(&replicas, |f| f.amplitude)),
            inverse_nu: estimate(fit.inverse_nu, &field(&replicas, |f| f.inverse_nu)),
            chi2: fit.chi2,
            dof: used.len() - 2,
        });
    PseudoCritical {
        bootstrap: rounds,
        points,
        shift_fits,
        width_fit,
    }
}

#[cfg(test)]
#[path = "pseudo_critical_tests.rs"]
mod tests;
