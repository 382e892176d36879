//! The fits recover the exponents of synthetic fragment masses drawn from known laws, within
//! their bootstrap errors.

use super::*;
use crate::analysis::dataset::datasets;
use crate::stats::{std_dev, SplitMix};
use crate::sweep_file::{CrackColumns, SweepRun};

const N: usize = 100_000;
const TAU: f64 = 1.5;

fn uniform(rng: &mut SplitMix) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

/// A mass s >= 1 (node masses) from the density s^-TAU exp(-s/s_star): Pareto, then rejection.
fn draw(rng: &mut SplitMix, s_star: f64) -> f64 {
    loop {
        let s = uniform(rng).powf(-1.0 / (TAU - 1.0));
        if uniform(rng) < (-s / s_star).exp() {
            return s;
        }
    }
}

/// The integral of s^-TAU exp(-s/s_star) over s >= 1 (trapezoid on a log grid).
fn norm(s_star: f64) -> f64 {
    let (n, top) = (20_000, (s_star * 60.0).ln());
    (0..n)
        .map(|k| {
            let (a, b) = (top * k as f64 / n as f64, top * (k + 1) as f64 / n as f64);
            let f = |u: f64| u.exp() * u.exp().powf(-TAU) * (-u.exp() / s_star).exp();
            0.5 * (f(a) + f(b)) * (b - a)
        })
        .sum()
}

/// Runs at loads 1, 2, 3, 4 with cut-offs s* = 100, 200, 400, 800 node masses: per run a
/// number of fragments B C(s*) so that F per realization is B m^-TAU exp(-m/s*) with the
/// same B at every load (so delta = TAU per realization), Mbar set to s*/2 exactly.
fn synthetic(seeds: u64) -> Dataset {
    let mut rng = SplitMix(17);
    let mut runs = Vec::new();
    for (i, s_star) in [100.0, 200.0, 400.0, 800.0].into_iter().enumerate() {
        let count = (600.0 * norm(s_star)).round() as usize;
        for seed in 0..seeds {
            let mut masses: Vec<f64> = (0..count)
                .map(|_| draw(&mut rng, s_star) / N as f64)
                .collect();
            masses.push(0.9);
            masses.sort_by(|a, b| b.total_cmp(a));
            runs.push(SweepRun {
                kind: "pressure".into(),
                load: 1.0 + i as f64,
                seed,
                n_nodes: N,
                m_max: 0.9,
                mbar: 0.5 * s_star / N as f64,
                n_fragments: count as f64,
                stop_reason: "relaxed".into(),
                damping: 0.1,
                cpu_s: 1.0,
                cracks: CrackColumns::MISSING,
                masses,
                line: String::new(),
            });
        }
    }
    datasets(&runs, &Options::default()).remove(0)
}

/// The value on all realizations and its bootstrap error over realizations.
fn with_error(ds: &Dataset, fit: impl Fn(&[f64]) -> f64) -> (f64, f64) {
    let n = ds.seeds.len();
    let mut rng = SplitMix(5);
    let resampled: Vec<f64> = (0..100).map(|_| fit(&rng.resample_weights(n))).collect();
    (fit(&vec![1.0; n]), std_dev(&resampled))
}

/// Within `k` standard errors.
fn within(what: &str, (value, err): (f64, f64), want: f64, k: f64) {
    assert!(err > 0.0 && err < 0.1, "{what}: error {err}");
    assert!(
        (value - want).abs() < k * err,
        "{what} = {value:.4} +- {err:.4}, want {want}"
    );
}

/// At each of the four loads within 3 standard errors (four independent 2-SE checks would fail
/// by chance one time in five), s* within 2 SE plus 5 %.
#[test]
fn the_cutoff_fit_recovers_tau_and_the_cutoff() {
    let ds = synthetic(8);
    let opts = Options::default();
    for (li, want) in [100.0, 200.0, 400.0, 800.0].into_iter().enumerate() {
        let fit = |w: &[f64]| fit_cutoff(&ds, li, w, &opts).unwrap();
        within("tau", with_error(&ds, |w| fit(w).tau), TAU, 3.0);
        let (s_star, err) = with_error(&ds, |w| fit(w).s_star);
        assert!(
            (s_star - want).abs() < 2.0 * err + 0.05 * want,
            "s* = {s_star} +- {err}, want {want}"
        );
        assert!(fit(&[1.0; 8]).deviance_per_dof < 1.5);
    }
}

#[test]
fn the_collapse_recovers_tau_and_delta_together() {
    let ds = synthetic(8);
    let opts = Options::default();
    let loads = [0, 1, 2, 3];
    let mbars: Vec<f64> = [100.0, 200.0, 400.0, 800.0]
        .map(|s| 0.5 * s / N as f64)
        .to_vec();
    let fit = |w: &[f64]| {
        fit_scaling(&ds, &loads, w, &mbars, &opts, Normalisation::PerRealization).unwrap()
    };
    within("tau", with_error(&ds, |w| fit(w).tau), TAU, 2.0);
    within("delta", with_error(&ds, |w| fit(w).delta), TAU, 2.0);
    let f = fit(&[1.0; 8]);
    assert!((f.x_star - 2.0).abs() < 0.2, "x* = {}", f.x_star);
    assert!(f.deviance_per_dof < 2.0, "{}", f.deviance_per_dof);
    // Per fragment F is divided by the number of fragments, which grows with s* like C(s*)
    // (fewer are lost to the cut-off), so delta exceeds TAU by d ln C / d ln Mbar.
    let per_fragment = fit_scaling(
        &ds,
        &loads,
        &[1.0; 8],
        &mbars,
        &opts,
        Normalisation::PerFragment,
    )
    .unwrap();
    let slope = (norm(800.0) / norm(100.0)).ln() / 8f64.ln();
    assert!(
        (per_fragment.delta - (TAU + slope)).abs() < 0.02,
        "per fragment delta {} vs {}",
        per_fragment.delta,
        TAU + slope
    );
    // One load cannot fix delta.
    assert!(fit_scaling(
        &ds,
        &[0],
        &[1.0; 8],
        &mbars,
        &opts,
        Normalisation::PerRealization
    )
    .is_none());
}

/// The power-law fit in a window of one's choice: far below the cut-off it finds the law's
/// tau; a window at the cut-off sees ln F = -tau ln m - m/s*, so its slope is tau plus the
/// slope of m/s* against ln m over the window's bins (least squares, computed here).
#[test]
fn a_fixed_mass_window_sees_the_local_slope() {
    use crate::analysis::mass_distribution::fit_tau_between;
    let ds = synthetic(8);
    let node = 1.0 / N as f64;
    let s_star = 800.0;
    let window = |lo: f64, hi: f64| (lo * node, hi * node);
    let fit = |w: &[f64], lo: f64, hi: f64| fit_tau_between(&ds, 3, w, window(lo, hi)).unwrap();
    let bend = |lo: f64, hi: f64| {
        let pts: Vec<(f64, f64)> = ds
            .mass_density(3, &[1.0; 8])
            .iter()
            .filter(|(m, f, _)| *m >= lo * node && *m <= hi * node && *f > 0.0)
            .map(|(m, _, _)| (m.ln(), m / node / s_star))
            .collect();
        crate::stats::fit_line(&pts).unwrap().slope
    };
    for (lo, hi) in [(2.0, 40.0), (200.0, 2000.0)] {
        let want = TAU + bend(lo, hi);
        let got = with_error(&ds, |w| fit(w, lo, hi).tau);
        assert!(got.1 > 0.0 && got.1 < 0.3, "error {}", got.1);
        assert!(
            (got.0 - want).abs() < 3.0 * got.1,
            "tau in {lo} .. {hi} node masses = {:.3} +- {:.3}, want {want:.3}",
            got.0,
            got.1
        );
    }
    assert!(bend(200.0, 2000.0) > 1.0, "the window at the cut-off bends");
}
