//! The statistics of a run's crack-tip speeds ([`crate::crack_speeds`]): what summary.json
//! reports as `cracks.tip_speed`, in units of c and of the network's own Rayleigh speed.

use crate::wave_speeds::WaveSpeeds;
use serde::{Deserialize, Serialize};

/// The tip speeds of a run, pooled over its breaks (summary.json's `cracks.tip_speed`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TipSpeedStats {
    /// Breaks with a tip speed.
    pub samples: u64,
    /// Their median, 90th percentile and maximum (units of c = sqrt(E / rho)).
    pub median: f64,
    pub p90: f64,
    pub max: f64,
    /// The network's own wave speeds (units of c), where its model was measured
    /// ([`crate::wave_speeds::measured`]).
    pub wave_speeds: Option<WaveSpeeds>,
    /// Median, 90th percentile and maximum in units of the Rayleigh speed c_R, with
    /// `wave_speeds`.
    pub median_over_c_r: Option<f64>,
    pub p90_over_c_r: Option<f64>,
    pub max_over_c_r: Option<f64>,
}

/// The q-quantile of sorted values (the ceil(q n)-th smallest).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[k]
}

impl TipSpeedStats {
    /// The statistics of `speeds` (m/s) on a network of bar speed `c` (m/s) and wave speeds
    /// `waves`; `None` without a finite speed.
    pub fn of(
        speeds: impl Iterator<Item = f64>,
        c: f64,
        waves: Option<WaveSpeeds>,
    ) -> Option<TipSpeedStats> {
        let mut v: Vec<f64> = speeds.filter(|s| s.is_finite()).map(|s| s / c).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let (median, p90, max) = (quantile(&v, 0.5), quantile(&v, 0.9), v[v.len() - 1]);
        let over = |s: f64| waves.map(|w| s / w.rayleigh);
        Some(TipSpeedStats {
            samples: v.len() as u64,
            median,
            p90,
            max,
            wave_speeds: waves,
            median_over_c_r: over(median),
            p90_over_c_r: over(p90),
            max_over_c_r: over(max),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_in_units_of_c_and_c_r() {
        let waves = WaveSpeeds::from_lame(0.25, 0.25);
        let s = TipSpeedStats::of([4.0, 1.0, 2.0, f64::INFINITY, 3.0].into_iter(), 2.0, waves);
        let s = s.unwrap();
        assert_eq!((s.samples, s.median, s.max), (4, 1.0, 2.0));
        assert_eq!(s.p90, 2.0);
        let c_r = waves.unwrap().rayleigh;
        assert!((s.max_over_c_r.unwrap() - 2.0 / c_r).abs() < 1e-12);
        assert_eq!(TipSpeedStats::of([].into_iter(), 1.0, None), None);
        assert_eq!(
            TipSpeedStats::of([1.0].into_iter(), 1.0, None)
                .unwrap()
                .max_over_c_r,
            None
        );
    }
}
