//! The finite-size fits recover the exponents of curves and distributions made from known
//! scaling forms.

use super::*;

fn order_curve(n: usize, x_c: f64, nu: f64, b: f64) -> SizeCurve {
    let l = (n as f64).sqrt();
    let x: Vec<f64> = (0..25).map(|k| 0.12 + 0.0025 * k as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .map(|x| l.powf(-b) * 0.5 * (1.0 - ((x - x_c) * l.powf(1.0 / nu) / 0.5).tanh()))
        .collect();
    SizeCurve {
        n_nodes: n,
        err: vec![0.005; x.len()],
        x,
        y,
    }
}

#[test]
fn the_order_collapse_recovers_x_c_nu_and_beta_over_nu() {
    let curves: Vec<SizeCurve> = [10_000, 20_000, 40_000, 80_000]
        .iter()
        .map(|&n| order_curve(n, 0.165, 1.5, 0.2))
        .collect();
    let c = fit_order_collapse(&curves, (0.13, 0.19)).unwrap();
    assert!((c.x_c - 0.165).abs() < 0.001, "{c:?}");
    assert!((c.nu - 1.5).abs() < 0.1, "{c:?}");
    assert!((c.beta_over_nu - 0.2).abs() < 0.051, "{c:?}");
    assert!(c.quality < 0.1 && !c.on_grid_edge, "{c:?}");
    // The wrong nu collapses worse.
    let wrong = collapse_quality(&curves, 0.165, 1.0 / 3.0, 0.2).unwrap().0;
    assert!(wrong > 10.0 * c.quality.max(1e-6), "{wrong} {c:?}");
}

#[test]
fn one_size_gives_no_collapse() {
    let curves = vec![order_curve(10_000, 0.165, 1.5, 0.0)];
    assert!(fit_order_collapse(&curves, (0.13, 0.19)).is_none());
}

#[test]
fn gamma_over_nu_is_the_slope_of_the_peaks_against_ln_l() {
    let peaks: Vec<PeakHeight> = [10_000usize, 20_000, 40_000]
        .iter()
        .map(|&n| {
            let l = (n as f64).sqrt();
            let height = 3.0 * l.powf(1.7);
            PeakHeight {
                n_nodes: n,
                load: 0.17,
                mbar_nodes: height,
                err: 0.02 * height,
            }
        })
        .collect();
    let (g, e) = gamma_over_nu(&peaks).unwrap();
    assert!((g - 1.7).abs() < 1e-9, "{g}");
    // Three points with 2 % errors over a factor 2 in L: the slope's error is 0.02 / sqrt(sum
    // of squared ln L distances).
    let spread = ((0.5f64 * 2f64.ln()).powi(2) * 2.0).sqrt();
    assert!((e - 0.02 / spread).abs() < 1e-9, "{e}");
}

fn power_law_distribution(n: usize, tau: f64, d: f64) -> SizeDistribution {
    let cut = 0.5 * (n as f64).powf(d);
    let points = (0..30)
        .map(|k| 10f64.powf(0.3 + 0.2 * k as f64))
        .map(|s| (s, s.powf(-tau) * (-s / cut).exp(), 1000))
        .filter(|p| p.1 > 1e-300 && p.0 < n as f64)
        .collect();
    SizeDistribution {
        n_nodes: n,
        load: 0.17,
        points,
    }
}

#[test]
fn the_mass_collapse_recovers_tau_and_d() {
    let dists: Vec<SizeDistribution> = [10_000, 20_000, 40_000, 80_000]
        .iter()
        .map(|&n| power_law_distribution(n, 1.4, 0.7))
        .collect();
    let c = fit_mass_collapse(&dists).unwrap();
    assert!((c.tau - 1.4).abs() < 0.03, "{c:?}");
    assert!((c.d - 0.7).abs() < 0.06 && !c.on_grid_edge, "{c:?}");
}

#[test]
fn local_slopes_of_a_power_law_are_flat_at_minus_tau() {
    let dist = power_law_distribution(1_000_000_000, 1.55, 1.0);
    let slopes = local_slopes(&dist);
    let (tau, err) = plateau(&slopes, (3.0, 1e4)).unwrap();
    assert!((tau - 1.55).abs() < 1e-3, "{tau}");
    assert!(err > 0.0 && err < 0.1);
    assert!(slope_drift(&slopes, (3.0, 1e4)).unwrap().abs() < 1e-3);
    // With the cut-off inside the range the slopes steepen: a drift, not a plateau.
    let cut = power_law_distribution(10_000, 1.55, 0.5);
    assert!(slope_drift(&local_slopes(&cut), (3.0, 1e4)).unwrap() < -0.1);
}
