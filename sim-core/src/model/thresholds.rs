//! Threshold disorder: each bond's strength factor s_b, which scales both of its thresholds
//! (eps_th = s_b eps_c and, for beams, theta_th = s_b theta_c).
//!
//! - uniform: s_b = 1 + s U(-1, 1), s = `breaking_strain_spread` (0: all equal, the paper);
//! - Weibull: s_b = (-ln(1 - U))^(1/m), m = `weibull_shape`, so P(eps_th < e) =
//!   1 - exp(-(e / eps_c)^m) (scale eps_c, mean eps_c Gamma(1 + 1/m)).
//!
//! A beam's bending threshold is s_b theta_c with one angle theta_c (`bending_threshold_rule`
//! "angle"), or eps_th l / h from its own breaking strain and rest length ("surface_strain").
//!
//! The draws come from their own random stream, so they do not disturb the placement of the
//! points.

use crate::config::{BendingRule, RunConfig, ThresholdDistribution};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// The strength factor of each of `n_bonds` bonds.
pub fn strength_factors(cfg: &RunConfig, n_bonds: usize) -> Vec<f64> {
    let mut rng = Pcg64::seed_from_u64(cfg.seed ^ 0x7468_7265_7368_6f6c);
    match cfg.threshold_distribution {
        ThresholdDistribution::Uniform if cfg.breaking_strain_spread > 0.0 => {
            let s = cfg.breaking_strain_spread;
            (0..n_bonds)
                .map(|_| 1.0 + s * rng.random_range(-1.0..=1.0))
                .collect()
        }
        ThresholdDistribution::Uniform => vec![1.0; n_bonds],
        ThresholdDistribution::Weibull => {
            let m = cfg.weibull_shape;
            (0..n_bonds)
                .map(|_| {
                    let u: f64 = rng.random_range(0.0..1.0);
                    (-(1.0 - u).ln()).powf(1.0 / m)
                })
                .collect()
        }
    }
}

/// Each bond's bending threshold theta_th (rad) from its strength factor, breaking strain
/// eps_th and rest length l.
pub fn bending_thresholds(
    cfg: &RunConfig,
    strength: &[f64],
    breaking_strain: &[f64],
    rest_length: &[f64],
) -> Vec<f64> {
    match cfg.bending_threshold_rule {
        BendingRule::Angle => {
            let theta_c = cfg.bending_threshold.unwrap_or(2.0 * cfg.breaking_strain);
            strength.iter().map(|s| theta_c * s).collect()
        }
        BendingRule::SurfaceStrain => breaking_strain
            .iter()
            .zip(rest_length)
            .map(|(eps, l)| eps * l / cfg.thickness)
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Weibull draws follow their distribution: the share below eps_c is 1 - 1/e, the
    /// mean is Gamma(1 + 1/m) (for m = 2: sqrt(pi)/2).
    #[test]
    fn weibull_factors_have_the_weibull_distribution() {
        let cfg = RunConfig {
            threshold_distribution: ThresholdDistribution::Weibull,
            weibull_shape: 2.0,
            ..RunConfig::default()
        };
        let s = strength_factors(&cfg, 200_000);
        let below = s.iter().filter(|&&x| x < 1.0).count() as f64 / s.len() as f64;
        assert!((below - (1.0 - (-1.0f64).exp())).abs() < 0.005, "{below}");
        let mean = s.iter().sum::<f64>() / s.len() as f64;
        assert!(
            (mean - std::f64::consts::PI.sqrt() / 2.0).abs() < 0.005,
            "{mean}"
        );
        assert!(s.iter().all(|&x| x > 0.0 && x.is_finite()));
    }

    #[test]
    fn uniform_factors_stay_in_their_band() {
        let cfg = RunConfig {
            breaking_strain_spread: 0.2,
            ..RunConfig::default()
        };
        let s = strength_factors(&cfg, 10_000);
        assert!(s.iter().all(|&x| (0.8..=1.2).contains(&x)));
        let mean = s.iter().sum::<f64>() / s.len() as f64;
        assert!((mean - 1.0).abs() < 0.01);
    }
}
