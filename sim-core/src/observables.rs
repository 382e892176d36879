//! Observables of a fragment mass list (DESIGN section 2).

use serde::{Deserialize, Serialize};

/// Per-run fragment statistics.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FragmentStats {
    pub n_fragments: usize,
    /// Largest fragment mass over total mass.
    pub m_max_over_m_tot: f64,
    /// Mass-weighted mean fragment mass without the largest fragment, M2 / M1 with
    /// M_k = sum m^k - M_max^k (0 if there is only one fragment).
    pub mbar: f64,
}

impl FragmentStats {
    /// From masses sorted largest first.
    pub fn from_masses(masses_desc: &[f64]) -> FragmentStats {
        if masses_desc.is_empty() {
            return FragmentStats::default();
        }
        let total: f64 = masses_desc.iter().sum();
        let m_max = masses_desc[0];
        let m1: f64 = masses_desc[1..].iter().sum();
        let m2: f64 = masses_desc[1..].iter().map(|m| m * m).sum();
        FragmentStats {
            n_fragments: masses_desc.len(),
            m_max_over_m_tot: m_max / total,
            mbar: if m1 > 0.0 { m2 / m1 } else { 0.0 },
        }
    }
}

/// Logarithmic histogram of fragment masses: F(m) = counts / (bin width * realizations).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MassHistogram {
    /// Geometric bin centres.
    pub centres: Vec<f64>,
    pub edges: Vec<f64>,
    pub density: Vec<f64>,
    pub counts: Vec<u64>,
}

/// Histogram with `bins_per_decade` logarithmic bins spanning [m_lo, m_hi]; masses outside are
/// ignored.
pub fn mass_histogram(
    masses: &[f64],
    m_lo: f64,
    m_hi: f64,
    bins_per_decade: usize,
    realizations: usize,
) -> MassHistogram {
    let decades = (m_hi / m_lo).log10().max(1e-9);
    let nb = ((decades * bins_per_decade as f64).ceil() as usize).max(1);
    let edges: Vec<f64> = (0..=nb)
        .map(|k| m_lo * 10f64.powf(decades * k as f64 / nb as f64))
        .collect();
    let mut counts = vec![0u64; nb];
    for &m in masses {
        if m < m_lo || m > m_hi {
            continue;
        }
        let k = (((m / m_lo).log10() / decades) * nb as f64).floor() as usize;
        counts[k.min(nb - 1)] += 1;
    }
    let density = counts
        .iter()
        .enumerate()
        .map(|(k, &c)| c as f64 / ((edges[k + 1] - edges[k]) * realizations.max(1) as f64))
        .collect();
    let centres = (0..nb).map(|k| (edges[k] * edges[k + 1]).sqrt()).collect();
    MassHistogram {
        centres,
        edges,
        density,
        counts,
    }
}

/// Period of an oscillation sampled as (t, y) about y = 0, from its zero crossings (linearly
/// interpolated; consecutive crossings are half a period apart). The first crossing is skipped
/// (the start transient). Returns the period and the number of crossings, or None with fewer
/// than four.
pub fn oscillation_period(samples: &[(f64, f64)]) -> Option<(f64, usize)> {
    let mut crossings = Vec::new();
    for w in samples.windows(2) {
        let ((t0, a), (t1, b)) = (w[0], w[1]);
        if a > 0.0 && b <= 0.0 || a < 0.0 && b >= 0.0 {
            crossings.push(t0 + (t1 - t0) * a / (a - b));
        }
    }
    let n = crossings.len();
    (n >= 4).then(|| (2.0 * (crossings[n - 1] - crossings[1]) / (n - 2) as f64, n))
}

#[cfg(test)]
mod tests {
    #[test]
    fn period_of_a_sampled_sine() {
        let s: Vec<(f64, f64)> = (0..1000)
            .map(|k| (k as f64 * 0.01, (k as f64 * 0.01 * 2.0).sin()))
            .collect();
        let (p, n) = super::oscillation_period(&s).unwrap();
        assert!((p - std::f64::consts::PI).abs() < 1e-4, "{p}");
        assert!(n >= 6);
    }

    use super::*;

    #[test]
    fn mbar_excludes_the_largest() {
        let s = FragmentStats::from_masses(&[10.0, 2.0, 1.0, 1.0]);
        assert_eq!(s.n_fragments, 4);
        assert!((s.m_max_over_m_tot - 10.0 / 14.0).abs() < 1e-15);
        assert!((s.mbar - 6.0 / 4.0).abs() < 1e-15);
    }

    #[test]
    fn histogram_normalisation() {
        let h = mass_histogram(&[1.0, 2.0, 5.0, 50.0], 1.0, 100.0, 1, 2);
        assert_eq!(h.counts, vec![3, 1]);
        assert!((h.density[0] - 3.0 / (9.0 * 2.0)).abs() < 1e-12);
    }
}
