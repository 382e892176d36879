//! Small numerical tools: means with standard errors, least-squares lines and Poisson
//! regression, a seeded generator for the bootstrap.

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
    /// Uniform in (0, 1], from the top 53 bits.
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }
    /// A standard normal draw (Box-Muller; one of the pair is dropped, for simplicity).
    pub fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
    /// One bootstrap resample of n realizations: how many times each is drawn (n draws with
    /// replacement), as the weights the fits take.
    pub fn resample_weights(&mut self, n: usize) -> Vec<f64> {
        let mut weights = vec![0.0; n];
        for _ in 0..n {
            weights[self.below(n)] += 1.0;
        }
        weights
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

/// Weighted least squares for y = sum_k beta_k z_k over rows (z, y, weight); `None` if the
/// normal equations are singular.
pub fn least_squares<const K: usize>(rows: &[([f64; K], f64, f64)]) -> Option<[f64; K]> {
    let mut a = [[0.0; K]; K];
    let mut b = [0.0; K];
    for (z, y, w) in rows {
        for i in 0..K {
            b[i] += w * z[i] * y;
            for j in 0..K {
                a[i][j] += w * z[i] * z[j];
            }
        }
    }
    solve(a, b)
}

/// Gaussian elimination with partial pivoting.
fn solve<const K: usize>(mut a: [[f64; K]; K], mut b: [f64; K]) -> Option<[f64; K]> {
    for c in 0..K {
        let p = (c..K).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 || !a[p][c].is_finite() {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        let pivot = a[c];
        for r in c + 1..K {
            let f = a[r][c] / pivot[c];
            for (x, p) in a[r][c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; K];
    for c in (0..K).rev() {
        let tail: f64 = (c + 1..K).map(|k| a[c][k] * x[k]).sum();
        x[c] = (b[c] - tail) / a[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Poisson regression (log link) by iteratively reweighted least squares: counts n ~
/// Poisson(exp(offset + beta . z)) for rows (z, offset, n). Returns beta and the deviance per
/// degree of freedom (the fit's quality: about 1 for a model the counts follow).
pub fn poisson_fit<const K: usize>(rows: &[([f64; K], f64, f64)]) -> Option<([f64; K], f64)> {
    if rows.len() <= K {
        return None;
    }
    // Start: least squares on ln n over the rows with counts.
    let start: Vec<([f64; K], f64, f64)> = rows
        .iter()
        .filter(|r| r.2 > 0.0)
        .map(|(z, off, n)| (*z, n.ln() - off, *n))
        .collect();
    let mut beta = least_squares(&start)?;
    for _ in 0..50 {
        let working: Vec<([f64; K], f64, f64)> = rows
            .iter()
            .map(|(z, off, n)| {
                let eta: f64 = z.iter().zip(&beta).map(|(a, b)| a * b).sum::<f64>();
                let mu = (eta + off).exp().max(1e-12);
                (*z, eta + (n - mu) / mu, mu)
            })
            .collect();
        let next = least_squares(&working)?;
        let change = next
            .iter()
            .zip(&beta)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        beta = next;
        if change < 1e-10 {
            break;
        }
    }
    let deviance: f64 = rows
        .iter()
        .map(|(z, off, n)| {
            let mu = (z.iter().zip(&beta).map(|(a, b)| a * b).sum::<f64>() + off).exp();
            let term = if *n > 0.0 { n * (n / mu).ln() } else { 0.0 };
            2.0 * (term - (n - mu))
        })
        .sum();
    Some((beta, deviance / (rows.len() - K) as f64))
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
    fn poisson_regression_recovers_its_parameters() {
        // Counts drawn from exp(1 + 0.5 z): large enough that the fit is within 0.02.
        let mut rng = SplitMix(3);
        let rows: Vec<([f64; 2], f64, f64)> = (0..40)
            .map(|i| {
                let z = i as f64 / 10.0;
                let mu: f64 = (1.0 + 0.5 * z).exp() * 50.0;
                // Normal approximation of a Poisson draw.
                let u = (rng.next_u64() as f64 / u64::MAX as f64).max(1e-12);
                let v = rng.next_u64() as f64 / u64::MAX as f64;
                let g = (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
                ([1.0, z], 50f64.ln(), (mu + g * mu.sqrt()).round().max(0.0))
            })
            .collect();
        let (b, per_dof) = poisson_fit(&rows).unwrap();
        assert!(
            (b[0] - 1.0).abs() < 0.02 && (b[1] - 0.5).abs() < 0.01,
            "{b:?}"
        );
        assert!(per_dof < 2.0, "{per_dof}");
        assert!(least_squares::<2>(&[([1.0, 1.0], 1.0, 1.0)]).is_none());
    }

    #[test]
    fn splitmix_is_reproducible() {
        let mut a = SplitMix(5);
        let mut b = SplitMix(5);
        assert_eq!(a.next_u64(), b.next_u64());
        assert!(a.below(7) < 7);
    }
}
