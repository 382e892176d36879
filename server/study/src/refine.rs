//! Refinement of a sweep's load grid where the mean M_max/M_tot drops most.
//!
//! A coarse grid cannot tell a steep continuous fall from a jump: both are one large step. The
//! extra loads are chosen once, from the runs of the coarse grid only, so the choice is the
//! same on every resume and in every shard (given the same coarse rows), and the refined runs
//! are ordinary rows of the sweep CSV.

use crate::loads::round_load;
use crate::sweep_file::SweepRun;

/// Mean M_max/M_tot per coarse load (in the order of `loads`) over the given seeds; an error
/// names the first (load, seed) of the coarse grid that has no row. Diverged runs count as
/// present but are left out of the mean (NaN if every run of a load diverged).
pub fn coarse_means(runs: &[SweepRun], loads: &[f64], seeds: &[u64]) -> Result<Vec<f64>, String> {
    loads
        .iter()
        .map(|&l| {
            let mut vals = Vec::new();
            for &s in seeds {
                let r = runs
                    .iter()
                    .find(|r| r.load.to_bits() == l.to_bits() && r.seed == s)
                    .ok_or_else(|| format!("no run at load {l}, seed {s} of the coarse grid"))?;
                if r.stop_reason != "diverged" && r.m_max.is_finite() {
                    vals.push(r.m_max);
                }
            }
            Ok(if vals.is_empty() {
                f64::NAN
            } else {
                vals.iter().sum::<f64>() / vals.len() as f64
            })
        })
        .collect()
}

/// `k` extra loads: one at a time, each goes to the interval between neighbouring coarse loads
/// whose drop per sub-interval, drop / (points already there + 1), is largest (ties: the lower
/// interval); an interval with p points is split evenly into p + 1 parts. Rises and NaN means
/// count as no drop. Returned ascending, rounded like `a:b:n` grids.
pub fn refined_loads(loads: &[f64], means: &[f64], k: usize) -> Vec<f64> {
    let mut pts: Vec<(f64, f64)> = loads.iter().copied().zip(means.iter().copied()).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let drops: Vec<f64> = pts
        .windows(2)
        .map(|w| {
            let d = w[0].1 - w[1].1;
            if d.is_finite() {
                d.max(0.0)
            } else {
                0.0
            }
        })
        .collect();
    if drops.iter().all(|&d| d <= 0.0) {
        return Vec::new();
    }
    let mut count = vec![0usize; drops.len()];
    for _ in 0..k {
        let best = (0..drops.len())
            .map(|i| (i, drops[i] / (count[i] + 1) as f64))
            .fold((0, f64::NEG_INFINITY), |b, x| if x.1 > b.1 { x } else { b });
        count[best.0] += 1;
    }
    let mut out = Vec::new();
    for (i, &p) in count.iter().enumerate() {
        let (a, b) = (pts[i].0, pts[i + 1].0);
        for j in 1..=p {
            let x = round_load(a + (b - a) * j as f64 / (p + 1) as f64);
            if x > a && x < b {
                out.push(x);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_go_where_the_curve_drops_most() {
        let loads = [1.0, 1.3, 1.6, 1.9, 2.2];
        let means = [1.0, 0.95, 0.9, 0.2, 0.1];
        assert_eq!(refined_loads(&loads, &means, 1), vec![1.75]);
        assert_eq!(refined_loads(&loads, &means, 3), vec![1.675, 1.75, 1.825]);
        // Unsorted input, a rise and a NaN are handled; a flat curve gets nothing.
        let r = refined_loads(&[2.2, 1.0, 1.6], &[0.1, f64::NAN, 0.9], 2);
        assert_eq!(r, vec![1.8, 2.0]);
        assert!(refined_loads(&loads, &[0.5; 5], 3).is_empty());
    }

    #[test]
    fn large_drops_share_points_by_their_size() {
        // Drops 0.5 and 0.25: 0.5/2 ties with 0.25/1, the lower interval wins the tie.
        let loads = [1.0, 2.0, 3.0];
        let means = [1.0, 0.5, 0.25];
        assert_eq!(
            refined_loads(&loads, &means, 2),
            vec![1.0 + 1.0 / 3.0, 1.0 + 2.0 / 3.0]
                .into_iter()
                .map(round_load)
                .collect::<Vec<_>>()
        );
        assert_eq!(refined_loads(&loads, &means, 3).len(), 3);
        assert_eq!(refined_loads(&loads, &means, 3)[2], 2.5);
    }
}
