//! One population or two? M_max/M_tot over the realizations at one load: an abrupt transition
//! shows two populations there (shells that held and shells that shattered), a continuous one
//! a single peak. The test: the likelihood ratio of a two- against a one-component normal
//! mixture, with its p value from a parametric bootstrap under the one-component fit (the
//! ratio has no chi-squared law: the one-component model sits on the mixture's boundary).

use crate::stats::SplitMix;
use serde::Serialize;

/// Realizations at a load from which the histogram and the test are made.
pub const MIN_REALIZATIONS: usize = 40;

/// The two fits and the test.
#[derive(Clone, Debug, Serialize)]
pub struct Bimodality {
    pub kind: String,
    pub n_nodes: usize,
    pub load: f64,
    pub realizations: usize,
    pub mean: f64,
    pub sd: f64,
    /// The two-component fit: weight of the lower component, both means and deviations.
    pub lower: Component,
    pub upper: Component,
    /// 2 (ln L2 - ln L1).
    pub likelihood_ratio: f64,
    /// (exceedances + 1) / (samples + 1) over the bootstrap samples drawn from one normal.
    pub p_value: f64,
    pub bootstrap_samples: usize,
    /// Counts of M_max/M_tot in `bins` equal bins over [0, 1].
    pub histogram: Vec<u64>,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct Component {
    pub weight: f64,
    pub mean: f64,
    pub sd: f64,
}

/// Variances are kept above this (a component on one value would make the likelihood endless).
const MIN_VARIANCE: f64 = 1e-4;

fn log_normal_density(x: f64, mean: f64, variance: f64) -> f64 {
    -0.5 * (2.0 * std::f64::consts::PI * variance).ln() - (x - mean).powi(2) / (2.0 * variance)
}

/// Mean, variance (maximum likelihood) and log-likelihood of one normal.
fn one_normal(x: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let variance = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).max(MIN_VARIANCE);
    let ll = x
        .iter()
        .map(|&v| log_normal_density(v, mean, variance))
        .sum();
    (mean, variance, ll)
}

/// ln of each component's weighted density at `v` under the mixture (p, m1, v1, m2, v2).
fn log_components(v: f64, [p, m1, v1, m2, v2]: [f64; 5]) -> (f64, f64) {
    (
        p.ln() + log_normal_density(v, m1, v1),
        (1.0 - p).ln() + log_normal_density(v, m2, v2),
    )
}

/// Log-likelihood of a two-normal mixture with parameters (p, m1, v1, m2, v2).
fn mixture_log_likelihood(x: &[f64], q: [f64; 5]) -> f64 {
    x.iter()
        .map(|&v| {
            let (a, b) = log_components(v, q);
            let top = a.max(b);
            top + ((a - top).exp() + (b - top).exp()).ln()
        })
        .sum()
}

/// The two-normal mixture by expectation maximisation, started from three splits of the sorted
/// values (30/70, 50/50, 70/30); the best of the three.
fn two_normals(x: &[f64], iterations: usize) -> ([f64; 5], f64) {
    let mut sorted = x.to_vec();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let n = x.len();
    let mut best = ([0.5, 0.0, 1.0, 0.0, 1.0], f64::NEG_INFINITY);
    for split in [0.3, 0.5, 0.7] {
        let k = ((split * n as f64) as usize).clamp(1, n - 1);
        let (a, b) = sorted.split_at(k);
        let (m1, v1, _) = one_normal(a);
        let (m2, v2, _) = one_normal(b);
        let mut q = [k as f64 / n as f64, m1, v1, m2, v2];
        for _ in 0..iterations {
            q = em_step(x, q);
        }
        let ll = mixture_log_likelihood(x, q);
        if ll > best.1 {
            best = (q, ll);
        }
    }
    best
}

/// One expectation-maximisation step of the two-normal mixture.
fn em_step(x: &[f64], q: [f64; 5]) -> [f64; 5] {
    let r: Vec<f64> = x
        .iter()
        .map(|&v| {
            let (a, b) = log_components(v, q);
            1.0 / (1.0 + (b - a).exp())
        })
        .collect();
    let s1: f64 = r.iter().sum();
    let s2 = x.len() as f64 - s1;
    let m1 = r.iter().zip(x).map(|(r, v)| r * v).sum::<f64>() / s1.max(1e-12);
    let m2 = r.iter().zip(x).map(|(r, v)| (1.0 - r) * v).sum::<f64>() / s2.max(1e-12);
    let v1 = r
        .iter()
        .zip(x)
        .map(|(r, v)| r * (v - m1).powi(2))
        .sum::<f64>()
        / s1.max(1e-12);
    let v2 = r
        .iter()
        .zip(x)
        .map(|(r, v)| (1.0 - r) * (v - m2).powi(2))
        .sum::<f64>()
        / s2.max(1e-12);
    [
        (s1 / x.len() as f64).clamp(1e-3, 1.0 - 1e-3),
        m1,
        v1.max(MIN_VARIANCE),
        m2,
        v2.max(MIN_VARIANCE),
    ]
}

fn likelihood_ratio(x: &[f64], iterations: usize) -> (f64, [f64; 5], (f64, f64)) {
    let (mean, variance, l1) = one_normal(x);
    let (q, l2) = two_normals(x, iterations);
    ((2.0 * (l2 - l1)).max(0.0), q, (mean, variance))
}

/// The test on the values `x` (M_max/M_tot of every realization at one load); `None` with
/// fewer than [`MIN_REALIZATIONS`] values.
pub fn bimodality(
    (kind, n_nodes, load): (&str, usize, f64),
    x: &[f64],
    bootstrap_samples: usize,
    seed: u64,
    bins: usize,
) -> Option<Bimodality> {
    if x.len() < MIN_REALIZATIONS || bins == 0 {
        return None;
    }
    let (lr, q, (mean, variance)) = likelihood_ratio(x, 300);
    let mut rng = SplitMix(seed ^ n_nodes as u64 ^ load.to_bits());
    let exceed = (0..bootstrap_samples)
        .filter(|_| {
            let y: Vec<f64> = x
                .iter()
                .map(|_| mean + variance.sqrt() * rng.normal())
                .collect();
            likelihood_ratio(&y, 100).0 >= lr
        })
        .count();
    let [p, m1, v1, m2, v2] = q;
    let (lower, upper) = {
        let a = Component {
            weight: p,
            mean: m1,
            sd: v1.sqrt(),
        };
        let b = Component {
            weight: 1.0 - p,
            mean: m2,
            sd: v2.sqrt(),
        };
        if a.mean <= b.mean {
            (a, b)
        } else {
            (b, a)
        }
    };
    let mut histogram = vec![0u64; bins];
    for &v in x {
        histogram[((v * bins as f64) as usize).min(bins - 1)] += 1;
    }
    Some(Bimodality {
        kind: kind.to_string(),
        n_nodes,
        load,
        realizations: x.len(),
        mean,
        sd: variance.sqrt(),
        lower,
        upper,
        likelihood_ratio: lr,
        p_value: (exceed + 1) as f64 / (bootstrap_samples + 1) as f64,
        bootstrap_samples,
        histogram,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn draws(rng: &mut SplitMix, n: usize, mean: f64, sd: f64) -> Vec<f64> {
        (0..n).map(|_| mean + sd * rng.normal()).collect()
    }

    #[test]
    fn two_separated_populations_are_found_with_their_weights() {
        let mut rng = SplitMix(7);
        let mut x = draws(&mut rng, 65, 0.44, 0.05);
        x.extend(draws(&mut rng, 35, 0.75, 0.04));
        let b = bimodality(("impact", 10000, 0.165), &x, 100, 1, 20).unwrap();
        assert!((b.lower.weight - 0.65).abs() < 0.08, "{b:?}");
        assert!((b.lower.mean - 0.44).abs() < 0.03 && (b.upper.mean - 0.75).abs() < 0.03);
        assert!(b.p_value < 0.02, "{b:?}");
        assert_eq!(b.histogram.iter().sum::<u64>(), 100);
    }

    #[test]
    fn one_normal_population_is_not_called_two() {
        // Five samples of one normal: the test's p value is uniform under it, so a p below
        // 0.01 in all five would be a broken test (chance: 1e-10).
        let small = (0..5)
            .filter(|&k| {
                let mut rng = SplitMix(100 + k);
                let x = draws(&mut rng, 80, 0.5, 0.1);
                bimodality(("impact", 10000, 0.2), &x, 60, k, 20)
                    .unwrap()
                    .p_value
                    < 0.01
            })
            .count();
        assert!(small <= 1, "{small} of 5 one-normal samples called bimodal");
    }

    #[test]
    fn too_few_realizations_give_no_test() {
        assert!(bimodality(("impact", 10000, 0.2), &[0.5; 39], 10, 1, 20).is_none());
    }
}
