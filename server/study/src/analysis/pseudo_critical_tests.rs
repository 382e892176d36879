//! The pseudo-critical points and their drift fits recover x_inf and 1/nu of curves made from
//! the finite-size scaling form M(x, L) = f((x - x_c(L)) L^(1/nu)), x_c(L) = x_inf + a L^(-1/nu).

use super::*;
use crate::analysis::dataset::datasets;
use crate::analysis::options::Options;
use crate::stats::SplitMix;
use crate::sweep_file::{CrackColumns, SweepRun};

const X_INF: f64 = 0.13;
const SHIFT: f64 = 1.2;
const INVERSE_NU: f64 = 0.75;
/// Mbar peaks this far (in scaled load) above x_c(L): x_peak drifts with the same x_inf and
/// 1/nu but a larger amplitude.
const MBAR_OFFSET: f64 = 0.1;

fn x_c(l: f64) -> f64 {
    X_INF + SHIFT * l.powf(-INVERSE_NU)
}

fn scaled(x: f64, n: usize) -> f64 {
    let l = (n as f64).sqrt();
    (x - x_c(l)) * l.powf(INVERSE_NU)
}

fn fall(u: f64) -> f64 {
    0.5 * (1.0 - (u / 0.5).tanh())
}

fn bump(u: f64) -> f64 {
    (1.0 / (u / 0.4).cosh()).powi(2)
}

fn grid(step: f64) -> Vec<f64> {
    let steps = (0.12 / step).round() as usize;
    (0..=steps).map(|k| 0.10 + step * k as f64).collect()
}

/// The averages of one size on `loads`: the mean falls as `fall`, the variance over 16
/// realizations peaks at x_c(L), Mbar at x_c(L) + MBAR_OFFSET L^(-1/nu).
fn synthetic_curves(n: usize, loads: &[f64]) -> Curves {
    let u: Vec<f64> = loads.iter().map(|&x| scaled(x, n)).collect();
    let realizations = 16.0;
    Curves {
        loads: loads.to_vec(),
        realizations: vec![realizations; loads.len()],
        m_max: u
            .iter()
            .map(|&u| (fall(u), (0.04 * bump(u) / realizations).sqrt()))
            .collect(),
        mbar: u
            .iter()
            .map(|&u| (0.01 * bump(u - MBAR_OFFSET), 1e-4))
            .collect(),
        n_fragments: vec![(50.0, 1.0); loads.len()],
    }
}

/// One quantity of a size's points.
type Get = fn(&SizePoints) -> Option<f64>;

/// Rows (L, point, error) of one kind of point at the sizes `ns`.
fn rows(ns: &[usize], step: f64, get: Get) -> Vec<(f64, f64, f64)> {
    ns.iter()
        .map(|&n| {
            let p = size_points(&synthetic_curves(n, &grid(step)));
            ((n as f64).sqrt(), get(&p).unwrap(), 1e-3)
        })
        .collect()
}

const FOUR_SIZES: [usize; 4] = [10_000, 20_000, 40_000, 80_000];
const POINTS: [(&str, Get); 3] = [
    ("x_half", |p| p.x_half),
    ("x_peak", |p| p.x_peak),
    ("x_var", |p| p.x_var),
];

#[test]
fn each_size_finds_its_own_transition_point() {
    for &n in &FOUR_SIZES {
        let l = (n as f64).sqrt();
        let p = size_points(&synthetic_curves(n, &grid(0.0025)));
        assert_eq!(p.half_crossings, 1, "{p:?}");
        assert!((p.x_half.unwrap() - x_c(l)).abs() < 1e-4, "{n}: {p:?}");
        assert!((p.x_var.unwrap() - x_c(l)).abs() < 1e-4, "{n}: {p:?}");
        let peak = x_c(l) + MBAR_OFFSET * l.powf(-INVERSE_NU);
        assert!((p.x_peak.unwrap() - peak).abs() < 1e-4, "{n}: {p:?}");
        // From the fall through 0.75 to that through 0.25: atanh(1/2) in scaled load.
        let width = 0.5f64.atanh() * l.powf(-INVERSE_NU);
        assert!((p.width.unwrap() / width - 1.0).abs() < 0.05, "{n}: {p:?}");
    }
}

#[test]
fn the_shift_fit_recovers_x_inf_and_inverse_nu_from_three_and_four_sizes() {
    for ns in [&FOUR_SIZES[..], &FOUR_SIZES[..3]] {
        for (name, get) in POINTS {
            let fit = fit_shift(&rows(ns, 0.0025, get)).unwrap();
            assert!((fit.x_inf - X_INF).abs() < 0.002, "{name} {ns:?}: {fit:?}");
            assert!(
                (fit.inverse_nu - INVERSE_NU).abs() < 0.1,
                "{name} {ns:?}: {fit:?}"
            );
            assert!(!fit.on_grid_edge, "{name} {ns:?}: {fit:?}");
        }
    }
}

#[test]
fn the_width_gives_inverse_nu() {
    let w = fit_width(&rows(&FOUR_SIZES, 0.0025, |p| p.width)).unwrap();
    assert!((w.inverse_nu - INVERSE_NU).abs() < 0.1, "{w:?}");
    let amplitude = 0.5f64.atanh();
    assert!((w.amplitude / amplitude - 1.0).abs() < 0.3, "{w:?}");
}

#[test]
fn a_drift_the_form_cannot_follow_is_on_the_scan_edge() {
    // Flat, then a drop: no x_inf + a L^(-1/nu) with 1/nu in 0.1..3 passes through it.
    let pts = [
        (100.0, 0.169, 0.002),
        (141.4, 0.169, 0.002),
        (200.0, 0.146, 0.002),
    ];
    let fit = fit_shift(&pts).unwrap();
    assert!(fit.on_grid_edge && fit.chi2 > 1.0, "{fit:?}");
    // Two sizes are no fit at all, nor is a point without an error.
    assert!(fit_shift(&pts[..2]).is_none() && fit_width(&pts[..2]).is_none());
    let no_error = [pts[0], pts[1], (200.0, 0.146, 0.0)];
    assert!(fit_shift(&no_error).is_none());
}

#[test]
fn a_curve_that_never_crosses_one_half_has_no_x_half() {
    let loads = grid(0.005);
    let mut c = synthetic_curves(10_000, &loads);
    for p in &mut c.m_max {
        p.0 = 0.6 + 0.3 * p.0;
    }
    let p = size_points(&c);
    assert_eq!((p.x_half, p.half_crossings), (None, 0), "{p:?}");
    assert!(p.width.is_none(), "{p:?}");
    // Nothing finite, or a single load: no point of any kind.
    c.m_max = vec![(f64::NAN, f64::NAN); loads.len()];
    c.mbar = c.m_max.clone();
    assert_eq!(size_points(&c), SizePoints::default());
    let one = synthetic_curves(10_000, &[0.15]);
    let p = size_points(&one);
    assert!(p.x_peak.is_none() && p.x_var.is_none() && p.x_half.is_none());
}

#[test]
fn a_peak_is_located_between_the_grid_loads_unless_it_is_at_an_end() {
    // A parabola on an uneven grid: the vertex exactly.
    let x = [0.10, 0.12, 0.125, 0.13, 0.14];
    let y: Vec<f64> = x.iter().map(|x| 1.0 - (x - 0.1237f64).powi(2)).collect();
    assert!((sub_grid_peak(&x, &y, 2).unwrap() - 0.1237).abs() < 1e-12);
    assert!(sub_grid_peak(&x, &y, 0).is_none() && sub_grid_peak(&x, &y, 4).is_none());
    // A flat top stays on its grid load.
    assert_eq!(
        sub_grid_peak(&x, &[0.0, 1.0, 1.0, 1.0, 0.0], 2),
        Some(0.125)
    );
}

/// Runs of `n` nodes at every load of `grid(0.005)`, each realization's transition shifted by
/// its own scaled amount, with a little noise.
fn runs_of(n: usize, seeds: u64, rng: &mut SplitMix) -> Vec<SweepRun> {
    let mut runs = Vec::new();
    for seed in 1..=seeds {
        let delta = 0.3 * rng.normal();
        for load in grid(0.005) {
            let load = crate::loads::round_load(load);
            let u = scaled(load, n) - delta;
            runs.push(SweepRun {
                kind: "impact".into(),
                load,
                seed,
                n_nodes: n,
                m_max: (fall(u) + 0.01 * rng.normal()).clamp(0.0, 1.0),
                mbar: 0.01 * bump(u - MBAR_OFFSET) * (1.0 + 0.02 * rng.normal()),
                n_fragments: 50.0,
                stop_reason: "relaxed".into(),
                damping: 0.1,
                cpu_s: 1.0,
                cracks: CrackColumns::MISSING,
                masses: Vec::new(),
                line: String::new(),
            });
        }
    }
    runs
}

fn analysed(ns: &[usize], seeds: u64) -> PseudoCritical {
    let mut rng = SplitMix(31);
    let runs: Vec<SweepRun> = ns
        .iter()
        .flat_map(|&n| runs_of(n, seeds, &mut rng))
        .collect();
    let sets = datasets(&runs, &Options::default());
    let curves: Vec<Curves> = sets
        .iter()
        .map(|d| d.curves(&vec![1.0; d.seeds.len()]))
        .collect();
    let pairs: Vec<(&Dataset, &Curves)> = sets.iter().zip(&curves).collect();
    pseudo_critical(&pairs, 100, 7)
}

#[test]
fn two_sizes_give_their_points_with_errors_and_no_fit() {
    let p = analysed(&FOUR_SIZES[..2], 8);
    assert_eq!(p.points.len(), 2);
    for s in &p.points {
        for e in [&s.x_half, &s.x_peak, &s.x_var, &s.width] {
            let e = e.as_ref().unwrap();
            assert!(e.err > 0.0 && e.err < 0.01 && e.n_boot > 90, "{s:?}");
        }
    }
    assert!(p.shift_fits.is_empty() && p.width_fit.is_none(), "{p:?}");
}

#[test]
fn realizations_with_scattered_thresholds_give_the_drift_within_its_errors() {
    let seeds = 32;
    let p = analysed(&FOUR_SIZES, seeds);
    // Each realization's threshold scatters by 0.3 in scaled load: the mean's crossing by
    // 0.3 / sqrt(seeds) L^(-1/nu), which the bootstrap must see.
    for s in &p.points {
        let expected = 0.3 / (seeds as f64).sqrt() * s.linear_size.powf(-INVERSE_NU);
        let e = s.x_half.as_ref().unwrap();
        assert!(
            e.err > 0.5 * expected && e.err < 2.0 * expected,
            "{s:?} {expected}"
        );
    }
    assert_eq!(p.shift_fits.len(), 3, "{p:?}");
    for f in &p.shift_fits {
        assert_eq!((f.sizes.as_slice(), f.dof), (&FOUR_SIZES[..], 1));
        assert!(f.x_inf.err > 0.0 && f.inverse_nu.err > 0.0, "{f:?}");
        assert!((f.x_inf.value - X_INF).abs() < 0.01, "{f:?}");
        assert!((f.inverse_nu.value - INVERSE_NU).abs() < 0.15, "{f:?}");
    }
    let w = p.width_fit.unwrap();
    assert!(
        (w.inverse_nu.value - INVERSE_NU).abs() < 2.0 * w.inverse_nu.err && w.inverse_nu.err < 0.1,
        "{w:?}"
    );
}
