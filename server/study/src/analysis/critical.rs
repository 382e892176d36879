//! The critical load x_c and the exponents of the branches beside it: M_max/M_tot and Mbar/M_tot
//! as power laws of the reduced distance t = |x - x_c| / x_c.

use crate::analysis::dataset::Curves;
use crate::analysis::options::Options;
use crate::analysis::transition;
use crate::loads::analysed_like_impact;
use crate::stats::fit_line;
use serde::Serialize;

/// Which side of x_c.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Above,
    Below,
}

/// Points (t, y) of one side within the window, t = |x - x_c| / x_c.
pub fn branch_points(
    loads: &[f64],
    y: &[f64],
    x_c: f64,
    side: Side,
    window: (f64, f64),
) -> Vec<(f64, f64)> {
    loads
        .iter()
        .zip(y)
        .filter_map(|(&x, &v)| {
            let t = match side {
                Side::Above => (x - x_c) / x_c,
                Side::Below => (x_c - x) / x_c,
            };
            (t >= window.0 && t <= window.1 && v > 0.0 && v.is_finite()).then_some((t, v))
        })
        .collect()
}

/// One power-law fit of a branch.
#[derive(Clone, Debug, Serialize)]
pub struct BranchFit {
    /// "m_max" or "mbar".
    pub quantity: &'static str,
    pub side: Side,
    /// The exponent with the paper's sign convention.
    pub exponent: f64,
    pub r2: f64,
    pub n_points: usize,
    /// Range of t actually used.
    pub t_range: (f64, f64),
    /// Amplitude: y = a t^slope.
    pub amplitude: f64,
    pub slope: f64,
}

fn fit_branch(
    quantity: &'static str,
    side: Side,
    loads: &[f64],
    y: &[f64],
    x_c: f64,
    window: (f64, f64),
) -> Option<BranchFit> {
    let points = branch_points(loads, y, x_c, side, window);
    if points.len() < 3 {
        return None;
    }
    let log_points: Vec<(f64, f64)> = points.iter().map(|p| (p.0.ln(), p.1.ln())).collect();
    let line = fit_line(&log_points)?;
    // Sign conventions of the paper: m_max above ~ t^-alpha, below ~ t^beta, mbar ~ t^-gamma.
    let exponent = match (quantity, side) {
        ("m_max", Side::Below) => line.slope,
        _ => -line.slope,
    };
    let t_min = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let t_max = points.iter().map(|p| p.0).fold(0.0, f64::max);
    Some(BranchFit {
        quantity,
        side,
        exponent,
        r2: line.r2,
        n_points: points.len(),
        t_range: (t_min, t_max),
        amplitude: line.intercept.exp(),
        slope: line.slope,
    })
}

/// The critical point and the branch fits at it.
#[derive(Clone, Debug, Serialize)]
pub struct CriticalFit {
    pub x_c: f64,
    /// Mean R^2 of the branch fits at x_c (the quantity maximised).
    pub score: f64,
    /// The interval searched last (after widening).
    pub search: (f64, f64),
    /// x_c is at an end of the last interval (it could not be widened further there).
    pub at_boundary: bool,
    pub at_low: bool,
    pub at_high: bool,
    /// Loads the first interval was widened by.
    pub widened: usize,
    pub branches: Vec<BranchFit>,
}

/// The branches used for a kind.
fn branch_list(kind: &str) -> Vec<(&'static str, Side)> {
    if analysed_like_impact(kind) {
        vec![
            ("m_max", Side::Above),
            ("m_max", Side::Below),
            ("mbar", Side::Above),
            ("mbar", Side::Below),
        ]
    } else {
        vec![("m_max", Side::Above), ("mbar", Side::Above)]
    }
}

/// The first interval in which x_c is searched, as indices of two loads: around the Mbar peak
/// (impact, continuous) or in the largest drop of M_max/M_tot (pressure, abrupt).
pub fn search_interval(kind: &str, curves: &Curves) -> Option<(usize, usize)> {
    let n = curves.loads.len();
    if n < 3 {
        return None;
    }
    if analysed_like_impact(kind) {
        let peak = (0..n)
            .filter(|&i| curves.mbar[i].0.is_finite())
            .max_by(|&a, &b| curves.mbar[a].0.total_cmp(&curves.mbar[b].0))?;
        Some((peak.saturating_sub(1), (peak + 1).min(n - 1)))
    } else {
        let (j, _) = transition::largest_drop(curves)?;
        Some((j - 1, j))
    }
}

/// Searches x_c from the first interval, widening it by one load at the end where the optimum
/// sits until the optimum is inside or the interval reaches the data's ends (a pressure
/// interval never grows above the first load past the jump: x_c lies below it).
pub fn critical_fit(kind: &str, curves: &Curves, opts: &Options) -> Option<CriticalFit> {
    let first = search_interval(kind, curves)?;
    critical_fit_from(kind, curves, opts, first)
}

/// [`critical_fit`] from the interval of load indices `first`.
pub fn critical_fit_from(
    kind: &str,
    curves: &Curves,
    opts: &Options,
    first: (usize, usize),
) -> Option<CriticalFit> {
    let last = curves.loads.len().checked_sub(1)?;
    let (mut lo, mut hi) = (first.0.min(last), first.1.min(last));
    let mut widened = 0;
    loop {
        let fit = fit_in(kind, curves, opts, (curves.loads[lo], curves.loads[hi]));
        let (grow_lo, grow_hi) = match &fit {
            Some(f) => (
                f.at_low && lo > 0,
                f.at_high && hi < last && analysed_like_impact(kind),
            ),
            // Nothing fits (too few points in a window): widen both ways.
            None => (lo > 0, hi < last && analysed_like_impact(kind)),
        };
        if !(grow_lo || grow_hi) {
            return fit.map(|f| CriticalFit { widened, ..f });
        }
        lo -= usize::from(grow_lo);
        hi += usize::from(grow_hi);
        widened += 1;
    }
}

/// Varies x_c over the interval (lo, hi) and keeps the one where the branches are straightest on
/// log-log axes (largest mean R^2, each branch with at least 3 points in its window).
fn fit_in(
    kind: &str,
    curves: &Curves,
    opts: &Options,
    (lo, hi): (f64, f64),
) -> Option<CriticalFit> {
    let m_max_means: Vec<f64> = curves.m_max.iter().map(|v| v.0).collect();
    let mbar_means: Vec<f64> = curves.mbar.iter().map(|v| v.0).collect();
    let branches = branch_list(kind);
    let n_candidates = opts.candidates.max(2);
    let mut best: Option<CriticalFit> = None;
    for k in 0..n_candidates {
        // Pressure: x_c strictly below the first load past the jump.
        let fraction = if analysed_like_impact(kind) {
            k as f64 / (n_candidates - 1) as f64
        } else {
            k as f64 / n_candidates as f64
        };
        let x_c = lo + (hi - lo) * fraction;
        if x_c <= 0.0 {
            continue;
        }
        // Branches above x_c are required; one below that cannot be fitted (fewer than 3
        // points with fragments in its window) counts as R^2 = 0.
        let mut fits = Vec::new();
        let mut r2_sum = 0.0;
        let mut all_above_fitted = true;
        for &(quantity, side) in &branches {
            let y = if quantity == "m_max" {
                &m_max_means
            } else {
                &mbar_means
            };
            let window = if side == Side::Above {
                opts.window_above
            } else {
                opts.window_below
            };
            match fit_branch(quantity, side, &curves.loads, y, x_c, window) {
                Some(fit) => {
                    r2_sum += fit.r2;
                    fits.push(fit);
                }
                None if side == Side::Below => {}
                None => all_above_fitted = false,
            }
        }
        if !all_above_fitted {
            continue;
        }
        let score = r2_sum / branches.len() as f64;
        if best.as_ref().is_none_or(|b| score > b.score) {
            best = Some(CriticalFit {
                x_c,
                score,
                search: (lo, hi),
                at_boundary: k == 0 || k == n_candidates - 1,
                at_low: k == 0,
                at_high: k == n_candidates - 1,
                widened: 0,
                branches: fits,
            });
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synthetic_impact() -> Curves {
        // M_max/M_tot = 0.4 t^-0.7 above x_c = 1.5, Mbar = 0.01 |t|^-0.8 both sides.
        let loads: Vec<f64> = (0..25).map(|i| 1.0 + 0.04 * i as f64).collect();
        let xc = 1.5;
        let m_max = loads
            .iter()
            .map(|&x| {
                let t = ((x - xc) / xc).abs().max(1e-3);
                if x > xc {
                    (0.02 * t.powf(-0.7)).min(1.0)
                } else {
                    (1.5 * t.powf(0.5)).min(1.0)
                }
            })
            .map(|v| (v, 0.0))
            .collect();
        let mbar = loads
            .iter()
            .map(|&x| (0.001 * ((x - xc) / xc).abs().max(1e-3).powf(-0.8), 0.0))
            .collect();
        Curves {
            realizations: vec![1.0; loads.len()],
            n_fragments: vec![(0.0, 0.0); loads.len()],
            loads,
            m_max,
            mbar,
        }
    }

    #[test]
    fn critical_search_recovers_a_synthetic_power_law() {
        let c = synthetic_impact();
        let opts = Options {
            window_above: (0.02, 0.5),
            window_below: (0.02, 0.3),
            ..Options::default()
        };
        let f = critical_fit("impact", &c, &opts).unwrap();
        assert!((f.x_c - 1.5).abs() < 0.01, "x_c = {}", f.x_c);
        for b in &f.branches {
            let want = match (b.quantity, b.side) {
                ("m_max", Side::Above) => 0.7,
                ("m_max", Side::Below) => 0.5,
                _ => 0.8,
            };
            assert!(
                (b.exponent - want).abs() < 0.05,
                "{} {:?}: {}",
                b.quantity,
                b.side,
                b.exponent
            );
        }
    }

    /// x_c = 1.5 lies outside the first interval [1.40, 1.48], whose best candidate is its upper
    /// end: the search widens it by a load until the optimum is inside, and finds the same x_c as from the right interval.
    #[test]
    fn the_search_widens_an_interval_that_misses_x_c() {
        let c = synthetic_impact();
        let opts = Options {
            window_above: (0.02, 0.5),
            window_below: (0.02, 0.3),
            ..Options::default()
        };
        let f = critical_fit_from("impact", &c, &opts, (10, 12)).unwrap();
        assert!((f.x_c - 1.5).abs() < 0.01, "x_c = {}", f.x_c);
        assert!(f.widened >= 1, "widened by {}", f.widened);
        // Without widening the optimum stays at the end of the first interval.
        let stuck = fit_in("impact", &c, &opts, (1.40, 1.48)).unwrap();
        assert!(stuck.at_high && stuck.x_c < 1.49, "{}", stuck.x_c);
        assert!(
            !f.at_boundary && f.search.0 < 1.5 && f.search.1 > 1.5,
            "{:?}",
            f.search
        );
        let direct = critical_fit("impact", &c, &opts).unwrap();
        assert_eq!(direct.widened, 0);
        assert!((direct.x_c - f.x_c).abs() < 0.01);
    }

    #[test]
    fn branch_points_respect_window_and_side() {
        let p = branch_points(
            &[0.5, 0.9, 1.1, 2.0],
            &[1.0; 4],
            1.0,
            Side::Above,
            (0.05, 0.5),
        );
        assert_eq!(p.len(), 1);
        assert!((p[0].0 - 0.1).abs() < 1e-12);
        let q = branch_points(
            &[0.5, 0.9, 1.1, 2.0],
            &[1.0; 4],
            1.0,
            Side::Below,
            (0.05, 0.5),
        );
        assert_eq!(q.len(), 2);
    }
}
