//! Do two sweeps hold the same physics? The acceptance check of a build that changes a run's
//! numbers: its sweep against a reference sweep of the same settings, load by load, on
//! realization-level quantities (M_max/M_tot, the fragment count, the broken fraction, the
//! share of broken bonds on fragment boundaries, and the fragment mass distribution), each
//! with a permutation test over the realizations and the p-values corrected for the number of
//! checks by Holm's step-down method. The realization is the unit: masses of one run are
//! correlated, so they are never pooled into one sample.

use crate::stats::SplitMix;
use crate::sweep_file::SweepRun;

/// One check: a quantity at one load, reference against candidate.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    pub load: f64,
    pub quantity: &'static str,
    /// (mean, standard error) over the realizations; for the mass distribution the mean and
    /// standard error of the realizations' mean log10 fragment mass, for orientation.
    pub reference: (f64, f64),
    pub candidate: (f64, f64),
    pub realizations: (usize, usize),
    /// The permutation test's p-value, and Holm's over all checks.
    pub p: f64,
    pub p_holm: f64,
}

/// Half-decade bins of log10(m / M_tot) for the mass distribution, from 10^-7 to 1.
const BINS: usize = 14;

/// A realization-level quantity of a run.
type Quantity = fn(&SweepRun) -> f64;

/// The scalar quantities compared, by name.
const SCALARS: [(&str, Quantity); 4] = [
    ("M_max/M_tot", |r| r.m_max),
    ("fragments", |r| r.n_fragments),
    ("broken fraction", |r| r.cracks.broken_fraction),
    ("boundary share", |r| r.cracks.boundary_fraction),
];

/// The checks of `candidate` against `reference` at every load both hold (loads equal to
/// 1e-9), with `permutations` random relabellings each (seeded by `seed`).
pub fn compare(
    reference: &[SweepRun],
    candidate: &[SweepRun],
    permutations: usize,
    seed: u64,
) -> Vec<Check> {
    let mut rng = SplitMix(seed);
    let mut checks = Vec::new();
    for load in common_loads(reference, candidate) {
        let at = |runs: &[SweepRun]| -> Vec<SweepRun> {
            runs.iter()
                .filter(|r| same_load(r.load, load))
                .cloned()
                .collect()
        };
        let (a, b) = (at(reference), at(candidate));
        for (quantity, value) in SCALARS {
            let (x, y): (Vec<f64>, Vec<f64>) =
                (a.iter().map(value).collect(), b.iter().map(value).collect());
            let rows: Vec<Vec<f64>> = x.iter().chain(&y).map(|v| vec![*v]).collect();
            checks.push(Check {
                load,
                quantity,
                reference: mean_se(&x),
                candidate: mean_se(&y),
                realizations: (x.len(), y.len()),
                p: permutation_p(&rows, x.len(), permutations, &mut rng),
                p_holm: f64::NAN,
            });
        }
        let rows: Vec<Vec<f64>> = a.iter().chain(&b).map(|r| histogram(&r.masses)).collect();
        let mean_log = |runs: &[SweepRun]| -> Vec<f64> {
            runs.iter().map(|r| mean_log_mass(&r.masses)).collect()
        };
        checks.push(Check {
            load,
            quantity: "mass distribution",
            reference: mean_se(&mean_log(&a)),
            candidate: mean_se(&mean_log(&b)),
            realizations: (a.len(), b.len()),
            p: permutation_p(&rows, a.len(), permutations, &mut rng),
            p_holm: f64::NAN,
        });
    }
    let adjusted = holm(&checks.iter().map(|c| c.p).collect::<Vec<_>>());
    for (c, p) in checks.iter_mut().zip(adjusted) {
        c.p_holm = p;
    }
    checks
}

fn same_load(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// The loads that both sets of runs hold, ascending.
fn common_loads(a: &[SweepRun], b: &[SweepRun]) -> Vec<f64> {
    let mut loads: Vec<f64> = a
        .iter()
        .map(|r| r.load)
        .filter(|&l| b.iter().any(|r| same_load(r.load, l)))
        .collect();
    loads.sort_by(f64::total_cmp);
    loads.dedup_by(|x, y| same_load(*x, *y));
    loads
}

/// Mean and standard error of the finite values.
fn mean_se(v: &[f64]) -> (f64, f64) {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    let n = f.len() as f64;
    let mean = f.iter().sum::<f64>() / n;
    (mean, crate::stats::std_dev(&f) / n.sqrt())
}

/// A run's fragment count per half-decade of log10(m / M_tot).
fn histogram(masses: &[f64]) -> Vec<f64> {
    let mut h = vec![0.0; BINS];
    for &m in masses.iter().filter(|m| **m > 0.0) {
        // Bin 0 holds (10^-0.5, 1], the last bin everything below 10^-6.5.
        let bin = (-2.0 * m.log10()).floor().max(0.0) as usize;
        h[bin.min(BINS - 1)] += 1.0;
    }
    h
}

fn mean_log_mass(masses: &[f64]) -> f64 {
    let logs: Vec<f64> = masses
        .iter()
        .filter(|m| **m > 0.0)
        .map(|m| m.log10())
        .collect();
    logs.iter().sum::<f64>() / logs.len().max(1) as f64
}

/// The distance between two groups of rows (the first `n_a` rows, the rest): the sum over the
/// columns of |mean_a - mean_b| / s, s the column's standard deviation over all rows (fixed
/// under relabelling; columns without spread count for nothing).
fn distance(rows: &[Vec<f64>], order: &[usize], n_a: usize, scale: &[f64]) -> f64 {
    let cols = scale.len();
    let (mut a, mut b) = (vec![0.0; cols], vec![0.0; cols]);
    for (k, &i) in order.iter().enumerate() {
        let sum = if k < n_a { &mut a } else { &mut b };
        for (s, v) in sum.iter_mut().zip(&rows[i]) {
            *s += v;
        }
    }
    let n_b = (order.len() - n_a) as f64;
    (0..cols)
        .filter(|&c| scale[c] > 0.0)
        .map(|c| (a[c] / n_a as f64 - b[c] / n_b).abs() / scale[c])
        .sum()
}

/// The p-value of the permutation test that the first `n_a` rows and the rest come from one
/// distribution: the share of random relabellings whose distance is at least the observed
/// one, (1 + count) / (1 + permutations). NaN if either group is empty.
pub fn permutation_p(
    rows: &[Vec<f64>],
    n_a: usize,
    permutations: usize,
    rng: &mut SplitMix,
) -> f64 {
    let n = rows.len();
    if n_a == 0 || n_a >= n {
        return f64::NAN;
    }
    let cols = rows[0].len();
    let scale: Vec<f64> = (0..cols)
        .map(|c| {
            let col: Vec<f64> = rows.iter().map(|r| r[c]).collect();
            let s = crate::stats::std_dev(&col);
            if s.is_finite() {
                s
            } else {
                0.0
            }
        })
        .collect();
    let mut order: Vec<usize> = (0..n).collect();
    let observed = distance(rows, &order, n_a, &scale);
    let mut at_least = 0usize;
    for _ in 0..permutations {
        for i in (1..n).rev() {
            order.swap(i, rng.below(i + 1));
        }
        // A relabelling as far apart as the data, up to rounding of the same sums.
        if distance(rows, &order, n_a, &scale) >= observed * (1.0 - 1e-12) {
            at_least += 1;
        }
    }
    (1 + at_least) as f64 / (1 + permutations) as f64
}

/// Holm's step-down adjusted p-values, in the order given: with the p-values sorted
/// ascending, p_(i) becomes max over j <= i of min(1, (m - j + 1) p_(j)) (1-based).
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut out = vec![f64::NAN; m];
    let mut running = 0.0f64;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// The checks as a markdown table, with the verdict at `alpha`.
pub fn markdown(checks: &[Check], alpha: f64) -> String {
    let mut s = String::from(
        "| load | quantity | reference (mean +- SE) | candidate (mean +- SE) | realizations | p | p (Holm) | verdict |\n|---|---|---|---|---|---|---|---|\n",
    );
    for c in checks {
        let verdict = if c.p_holm < alpha {
            "differs"
        } else {
            "agrees"
        };
        s.push_str(&format!(
            "| {} | {} | {:.4} +- {:.4} | {:.4} +- {:.4} | {} / {} | {:.4} | {:.4} | {verdict} |\n",
            c.load,
            c.quantity,
            c.reference.0,
            c.reference.1,
            c.candidate.0,
            c.candidate.1,
            c.realizations.0,
            c.realizations.1,
            c.p,
            c.p_holm
        ));
    }
    s
}

#[cfg(test)]
#[path = "compare_tests.rs"]
mod tests;
