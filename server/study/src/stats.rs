//! Small numerical tools: means with standard errors, least-squares lines, a seeded generator
//! for the bootstrap.

/// Mean and standard error of the mean of weighted samples (weights = bootstrap multiplicities).
pub fn mean_err(values: &[(f64, f64)]) -> (f64, f64) {
    let w: f64 = values.iter().map(|v| v.1).sum();
    if w <= 0.0 {
        return (f64::NAN, f64::NAN);
    }
    let m = values.iter().map(|v| v.0 * v.1).sum::<f64>() / w;
    if w <= 1.0 {
        return (m, f64::NAN);
    }
    let var = values.iter().map(|v| v.1 * (v.0 - m).powi(2)).sum::<f64>() / (w - 1.0);
    (m, (var / w).sqrt())
}

/// A least-squares line y = a + b x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    pub intercept: f64,
    pub slope: f64,
    pub r2: f64,
    pub n: usize,
}

/// Ordinary least squares; None with fewer than 2 distinct x.
pub fn fit_line(pts: &[(f64, f64)]) -> Option<Line> {
    let n = pts.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / nf;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let r2 = if syy > 0.0 {
        (sxy * sxy) / (sxx * syy)
    } else {
        1.0
    };
    Some(Line {
        intercept: my - slope * mx,
        slope,
        r2,
        n,
    })
}

/// SplitMix64: a tiny, seeded, reproducible generator (the bootstrap needs nothing better).
#[derive(Clone, Debug)]
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in 0 .. n.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Standard deviation of the finite values (NaN if fewer than 2).
pub fn std_dev(v: &[f64]) -> f64 {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.len() < 2 {
        return f64::NAN;
    }
    let m = f.iter().sum::<f64>() / f.len() as f64;
    (f.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (f.len() - 1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_fit_recovers_slope() {
        let pts: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, 2.0 - 0.5 * i as f64)).collect();
        let l = fit_line(&pts).unwrap();
        assert!((l.slope + 0.5).abs() < 1e-12 && (l.intercept - 2.0).abs() < 1e-12);
        assert!((l.r2 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn mean_and_error() {
        let (m, e) = mean_err(&[(1.0, 1.0), (3.0, 1.0)]);
        assert!((m - 2.0).abs() < 1e-12);
        assert!((e - 1.0).abs() < 1e-12);
        // Multiplicity 2 counts a sample twice.
        let (m2, _) = mean_err(&[(1.0, 2.0), (4.0, 1.0)]);
        assert!((m2 - 2.0).abs() < 1e-12);
    }

    #[test]
    fn splitmix_is_reproducible() {
        let mut a = SplitMix(5);
        let mut b = SplitMix(5);
        assert_eq!(a.next_u64(), b.next_u64());
        assert!(a.below(7) < 7);
    }
}
