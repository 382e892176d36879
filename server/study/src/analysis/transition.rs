//! Continuous or abrupt: how the mean largest fragment M_max/M_tot falls with the load.
//!
//! A jump stays a single step between two neighbouring loads however fine the grid is made; a
//! steep but continuous fall spreads over more and more steps as the grid is refined where it
//! falls (the sweep's `--refine`). Both checks use the same two numbers, so the impact check is
//! judged by the yardstick that the pressure jump passes, not by a threshold of its own.
//!
//! A jump is a property of one realization: realizations whose thresholds scatter by more than
//! the grid spacing average to a mean curve that falls over several steps, and more seeds make
//! it smoother still. So "abrupt" asks that every realization falls in one step; "continuous"
//! asks it of the mean, where a mixture of scattered jumps is caught by the lack of runs in
//! intermediate states.

use crate::analysis::dataset::Curves;

/// A fall is continuous only if no single step between neighbouring loads carries this
/// fraction of the total fall (a jump carries all of it at any grid spacing).
pub const MAX_STEP_FRACTION: f64 = 0.5;

/// A continuous transition passes through intermediate states: at least this fraction of all
/// runs has 0.2 < M_max/M_tot < 0.8; an abrupt one has fewer.
pub const MIN_INTERMEDIATE: f64 = 0.05;

/// The largest drop of the mean M_max/M_tot between neighbouring loads: (j, drop) for the step
/// from load j - 1 to load j.
pub fn largest_drop(c: &Curves) -> Option<(usize, f64)> {
    let mean: Vec<f64> = c.m_max.iter().map(|v| v.0).collect();
    largest_drop_of(&mean)
}

/// The largest drop between neighbouring values: (j, drop) for the step from j - 1 to j.
fn largest_drop_of(m_max: &[f64]) -> Option<(usize, f64)> {
    (1..m_max.len())
        .map(|j| (j, m_max[j - 1] - m_max[j]))
        .filter(|(_, d)| d.is_finite())
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// How the mean curve falls, from the curve and the M_max/M_tot of every run.
#[derive(Clone, Debug)]
pub struct Fall {
    pub first: f64,
    pub last: f64,
    /// Largest drop between neighbouring loads and the two loads.
    pub step: f64,
    pub step_loads: (f64, f64),
    /// step / (first - last).
    pub step_fraction: f64,
    /// Fraction of runs with 0.2 < M_max/M_tot < 0.8.
    pub intermediate: f64,
    /// Per realization (seed), its own largest drop between neighbouring loads over its own
    /// fall; None for a realization with fewer than two runs or a fall of less than a half.
    pub realization_step_fractions: Vec<Option<f64>>,
}

/// A realization's largest drop between neighbouring loads over its fall (first - last), given
/// its M_max/M_tot in load order; None unless it has two runs and falls by at least a half.
fn realization_step_fraction(m_max: &[f64]) -> Option<f64> {
    let fall = m_max.first()? - m_max.last()?;
    let (_, step) = largest_drop_of(m_max)?;
    (fall >= 0.5).then_some(step / fall)
}

impl Fall {
    /// From the mean curve and M_max/M_tot of every run as `runs[load][seed]` (None: no run).
    pub fn new(c: &Curves, runs: &[Vec<Option<f64>>]) -> Fall {
        let run_m_max: Vec<f64> = runs.iter().flatten().flatten().copied().collect();
        let seeds = runs.iter().map(Vec::len).max().unwrap_or(0);
        let realization_step_fractions = (0..seeds)
            .map(|s| {
                let curve: Vec<f64> = runs
                    .iter()
                    .filter_map(|row| row.get(s).copied().flatten())
                    .collect();
                realization_step_fraction(&curve)
            })
            .collect();
        let first = c.m_max.first().map_or(f64::NAN, |v| v.0);
        let last = c.m_max.last().map_or(f64::NAN, |v| v.0);
        let (step, step_loads) = match largest_drop(c) {
            Some((j, d)) => (d, (c.loads[j - 1], c.loads[j])),
            None => (f64::NAN, (f64::NAN, f64::NAN)),
        };
        let mid = run_m_max.iter().filter(|&&m| m > 0.2 && m < 0.8).count();
        Fall {
            first,
            last,
            step,
            step_loads,
            step_fraction: step / (first - last),
            intermediate: mid as f64 / run_m_max.len().max(1) as f64,
            realization_step_fractions,
        }
    }

    /// The smallest and largest step fraction of a single realization (NaN if a realization
    /// has no fall to measure).
    pub fn realization_step_range(&self) -> (f64, f64) {
        let all: Option<Vec<f64>> = self.realization_step_fractions.iter().copied().collect();
        match all {
            Some(v) if !v.is_empty() => (
                v.iter().copied().fold(f64::INFINITY, f64::min),
                v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ),
            _ => (f64::NAN, f64::NAN),
        }
    }

    /// From nearly intact to broken, with no step carrying MAX_STEP_FRACTION of the fall and
    /// intermediate states in single runs.
    pub fn continuous(&self) -> bool {
        self.first >= 0.8
            && self.last <= 0.3
            && self.step_fraction < MAX_STEP_FRACTION
            && self.intermediate >= MIN_INTERMEDIATE
    }

    /// From intact to shattered, every realization falling in one step that carries at least
    /// MAX_STEP_FRACTION of its fall, and (almost) no run in between.
    pub fn abrupt(&self) -> bool {
        self.first >= 0.9
            && self.last <= 0.1
            && self.realization_step_range().0 >= MAX_STEP_FRACTION
            && self.intermediate < MIN_INTERMEDIATE
    }

    /// The realizations' step fractions as a range, and how many could not be measured.
    fn realization_steps_text(&self) -> String {
        let measured: Vec<f64> = self
            .realization_step_fractions
            .iter()
            .flatten()
            .copied()
            .collect();
        let range = if measured.is_empty() {
            "not measured".to_string()
        } else {
            format!(
                "{:.2} to {:.2} of its fall",
                measured.iter().copied().fold(f64::INFINITY, f64::min),
                measured.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            )
        };
        let (n, missing) = (
            self.realization_step_fractions.len(),
            self.realization_step_fractions.len() - measured.len(),
        );
        if missing == 0 {
            range
        } else {
            format!("{range}, not measured in {missing} of {n} realizations (fewer than two runs, or a fall of less than a half)")
        }
    }

    pub fn describe(&self) -> String {
        format!(
            "mean M_max/M_tot from {:.3} to {:.3}; largest step between neighbouring loads {:.3} ({} -> {}), {:.2} of the total fall (continuous: < {MAX_STEP_FRACTION}); a single realization's largest step is {} (abrupt: all >= {MAX_STEP_FRACTION}); {:.1} % of runs have 0.2 < M_max/M_tot < 0.8 (continuous: >= {:.0} %)",
            self.first,
            self.last,
            self.step,
            self.step_loads.0,
            self.step_loads.1,
            self.step_fraction,
            self.realization_steps_text(),
            100.0 * self.intermediate,
            100.0 * MIN_INTERMEDIATE
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Curves and per-run values of M_max/M_tot(load, seed) on a grid of loads.
    fn sample(
        loads: &[f64],
        seeds: usize,
        f: impl Fn(f64, usize) -> f64,
    ) -> (Curves, Vec<Vec<Option<f64>>>) {
        let mut runs = Vec::new();
        let mut m_max = Vec::new();
        for &x in loads {
            let v: Vec<f64> = (0..seeds).map(|s| f(x, s)).collect();
            m_max.push((v.iter().sum::<f64>() / seeds as f64, 0.0));
            runs.push(v.into_iter().map(Some).collect());
        }
        let n = loads.len();
        let c = Curves {
            loads: loads.to_vec(),
            realizations: vec![seeds as f64; n],
            m_max,
            mbar: vec![(0.0, 0.0); n],
            n_fragments: vec![(0.0, 0.0); n],
        };
        (c, runs)
    }

    fn grid(a: f64, b: f64, h: f64) -> Vec<f64> {
        let n = ((b - a) / h).round() as usize;
        (0..=n).map(|k| a + h * k as f64).collect()
    }

    /// Every run falls smoothly from 1 to 0 over a width of ~0.35 around 2 (seed-dependent shift).
    fn smooth(x: f64, s: usize) -> f64 {
        let xc = 2.0 + 0.02 * s as f64;
        1.0 / (1.0 + ((x - xc) / 0.08).exp())
    }

    /// Every run jumps from 1 to a few per cent at the same load, 2.0031.
    fn jump(x: f64, s: usize) -> f64 {
        if x < 2.0031 {
            1.0
        } else {
            0.01 + 0.005 * s as f64
        }
    }

    #[test]
    fn smooth_fall_is_continuous_once_resolved() {
        // Coarse: one 0.3 step straddles most of the fall, as in a too coarse sweep.
        let (c, r) = sample(&grid(1.25, 2.75, 0.3), 4, smooth);
        let coarse = Fall::new(&c, &r);
        assert!(!coarse.continuous(), "{}", coarse.describe());
        let (c, r) = sample(&grid(1.1, 2.9, 0.05), 4, smooth);
        let fine = Fall::new(&c, &r);
        assert!(fine.continuous(), "{}", fine.describe());
        assert!(!fine.abrupt());
    }

    #[test]
    fn jump_stays_abrupt_at_any_spacing() {
        for h in [0.3, 0.05, 0.01, 0.002] {
            let (c, r) = sample(&grid(1.1, 2.9, h), 4, jump);
            let f = Fall::new(&c, &r);
            assert!(!f.continuous(), "h = {h}: {}", f.describe());
            assert!(f.abrupt(), "h = {h}: {}", f.describe());
            assert!(f.step_fraction > 0.7, "h = {h}: {}", f.describe());
        }
    }

    /// Every run jumps from 1 to a few per cent, but the threshold scatters from seed to seed
    /// over several grid steps, as between the seeds of a finite shell.
    fn scattered_jump(x: f64, s: usize) -> f64 {
        if x < 2.0031 + 0.07 * s as f64 {
            1.0
        } else {
            0.02
        }
    }

    #[test]
    fn scattered_jumps_are_abrupt_though_their_mean_is_not_one_step() {
        let (c, r) = sample(&grid(1.5, 2.5, 0.02), 4, scattered_jump);
        let f = Fall::new(&c, &r);
        assert!(f.step_fraction < 0.3, "{}", f.describe());
        assert_eq!(f.realization_step_range(), (1.0, 1.0));
        assert!(f.abrupt(), "{}", f.describe());
        assert!(!f.continuous(), "{}", f.describe());
    }

    #[test]
    fn a_realization_without_a_fall_is_not_abrupt() {
        // Seed 1 never breaks on this grid: its fall cannot be measured, so nothing is abrupt.
        let (c, r) = sample(&grid(1.5, 2.5, 0.05), 2, |x, s| {
            if s == 0 {
                jump(x, s)
            } else {
                1.0
            }
        });
        let f = Fall::new(&c, &r);
        assert_eq!(f.realization_step_fractions[1], None);
        assert!(!f.abrupt(), "{}", f.describe());
        assert!(
            f.describe()
                .contains("is 1.00 to 1.00 of its fall, not measured in 1 of 2 realizations"),
            "{}",
            f.describe()
        );
    }

    #[test]
    fn missing_runs_are_skipped_in_a_realization() {
        let (c, mut r) = sample(&grid(1.5, 2.5, 0.1), 2, jump);
        r[3][1] = None;
        let f = Fall::new(&c, &r);
        assert_eq!(f.realization_step_fractions.len(), 2);
        assert!(f
            .realization_step_fractions
            .iter()
            .all(|s| s.is_some_and(|v| v > 0.99)));
    }
}
