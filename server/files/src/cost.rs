//! What a run will cost, known from its config before it starts: time steps, series rows,
//! recording frames and recording bytes; and the limits a server (or the CLI without
//! `--force`) puts on them.
//!
//! Before the mesh exists the time step is estimated from the natural units: the stable step
//! of a Poisson-disk spring network is about 1.5-1.75 R/c / sqrt(N) (beams about 0.8-1,
//! uniform placement 0.25-0.45, fewer with damping), so the estimate takes the largest of
//! these, and never counts more steps than the run takes. Once the mesh is built,
//! [`RunCost::with_step`] with the real step gives the exact bound, which the server and the
//! CLI check again.

use sim_core::config::{format_number, ConfigError, RunConfig};

/// Default `--max-steps`: every README example and preset needs far fewer.
pub const DEFAULT_MAX_STEPS: u64 = 10_000_000;
/// Default `--max-series-rows`: about 50 MB of series.csv.
pub const DEFAULT_MAX_SERIES_ROWS: u64 = 200_000;
/// Default `--max-recording-bytes`: 4 GiB.
pub const DEFAULT_MAX_RECORDING_BYTES: u64 = 4 << 30;

/// Recording bytes per node of the static part (mesh, classes) and of one frame (positions
/// as f32 and, after breaks, colours and fragment ids); measured 12-14 B per node and frame.
const RECORDING_STATIC_PER_NODE: f64 = 64.0;
const RECORDING_FRAME_PER_NODE: f64 = 16.0;
/// Recording bytes of one scalar sample (a dozen scalars with their times).
const RECORDING_PER_SAMPLE: f64 = 256.0;
const RECORDING_FIXED: f64 = 1_048_576.0;

/// The limits on a run's cost.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct CostLimits {
    pub max_steps: u64,
    pub max_series_rows: u64,
    pub max_recording_bytes: u64,
}

impl Default for CostLimits {
    fn default() -> Self {
        CostLimits {
            max_steps: DEFAULT_MAX_STEPS,
            max_series_rows: DEFAULT_MAX_SERIES_ROWS,
            max_recording_bytes: DEFAULT_MAX_RECORDING_BYTES,
        }
    }
}

/// Upper bounds of what a run produces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct RunCost {
    /// Time steps, the final diagnostic step included.
    pub steps: u64,
    /// Rows of series.csv.
    pub series_rows: u64,
    /// Recorded frames (0 without a recording).
    pub frames: u64,
    /// Bytes of the recording (0 without one).
    pub recording_bytes: u64,
}

/// A count as an integer; NaN (a zero step) and overflow count as unbounded.
fn count(x: f64) -> u64 {
    if x.is_nan() {
        u64::MAX
    } else {
        x.ceil() as u64
    }
}

/// Largest plausible stable step, in R/c times sqrt(N) (see the module doc).
const STEP_TRANSIT_SQRT_N: f64 = 1.75;

/// The interval between the frames a run writes out (s): `record_interval` R/c, by default
/// 1/10 of the breathing period (the recording's frames, and `run --export`'s default).
pub fn frame_interval(cfg: &RunConfig) -> f64 {
    let units = cfg.natural_units();
    cfg.record_interval
        .map_or(units.breathing_period / 10.0, |s| s * units.transit_time)
}

impl RunCost {
    /// The cost with the time step estimated from the config (before the mesh is built).
    pub fn estimate(cfg: &RunConfig) -> RunCost {
        let units = cfg.natural_units();
        let zeta = cfg.damping.max(cfg.rotational_damping);
        let dt_stable = STEP_TRANSIT_SQRT_N * units.transit_time / (cfg.nodes as f64).sqrt()
            * ((1.0 + zeta * zeta).sqrt() - zeta);
        RunCost::with_step(cfg, cfg.dt_fraction * dt_stable, cfg.nodes)
    }

    /// The cost with the run's real time step `dt` (s) on `nodes` nodes.
    pub fn with_step(cfg: &RunConfig, dt: f64, nodes: usize) -> RunCost {
        let units = cfg.natural_units();
        let t_max = cfg.max_time * units.transit_time;
        // The loop stops at the first step with t >= t_max, then one diagnostic step.
        let steps = count(t_max / dt).saturating_add(2);
        let every = |interval: f64| count(t_max / interval.max(dt)).saturating_add(2).min(steps);
        let sample = cfg
            .sample_interval
            .map_or(units.breathing_period / 50.0, |s| s * units.transit_time);
        let series_rows = every(sample);
        let (frames, recording_bytes) = if cfg.record {
            let frames = every(frame_interval(cfg));
            let n = nodes as f64;
            let bytes = RECORDING_FIXED
                + RECORDING_STATIC_PER_NODE * n
                + frames as f64 * RECORDING_FRAME_PER_NODE * n
                + series_rows as f64 * RECORDING_PER_SAMPLE;
            (frames, count(bytes))
        } else {
            (0, 0)
        };
        RunCost {
            steps,
            series_rows,
            frames,
            recording_bytes,
        }
    }

    /// Refuses a cost over `limits`, naming the field that asks for it and the limit's flag.
    pub fn check(&self, cfg: &RunConfig, limits: &CostLimits) -> Result<(), ConfigError> {
        let over = |field: &str, what: &str, need: u64, max: u64, flag: &str| {
            Err(ConfigError {
                field: field.into(),
                message: format!(
                    "this run needs about {} {what}, more than the limit of {max} ({flag})",
                    format_number(need as f64)
                ),
            })
        };
        if self.steps > limits.max_steps {
            let field = if cfg.dt_fraction < 0.01 {
                "dt_fraction"
            } else {
                "max_time"
            };
            return over(
                field,
                "time steps",
                self.steps,
                limits.max_steps,
                "--max-steps",
            );
        }
        if self.series_rows > limits.max_series_rows {
            let field = match cfg.sample_interval {
                Some(_) => "sample_interval",
                None => "max_time",
            };
            let max = limits.max_series_rows;
            return over(
                field,
                "series rows",
                self.series_rows,
                max,
                "--max-series-rows",
            );
        }
        if self.recording_bytes > limits.max_recording_bytes {
            let field = match cfg.record_interval {
                Some(_) => "record_interval",
                None => "record",
            };
            let (need, max) = (self.recording_bytes, limits.max_recording_bytes);
            return over(
                field,
                "bytes of recording",
                need,
                max,
                "--max-recording-bytes",
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_core::Loading;

    #[test]
    fn the_default_run_fits_and_each_excess_names_its_field() {
        let limits = CostLimits::default();
        let cfg = RunConfig::default();
        let cost = RunCost::estimate(&cfg);
        assert!(cost.steps > 1000 && cost.steps < 100_000, "{cost:?}");
        assert_eq!(cost.check(&cfg, &limits), Ok(()));
        let field = |cfg: &RunConfig| {
            RunCost::estimate(cfg)
                .check(cfg, &limits)
                .map_err(|e| e.field)
                .err()
        };
        let tiny_step = RunConfig {
            nodes: 4,
            dt_fraction: 1e-9,
            sample_interval: Some(1e-12),
            loading: Loading::impact(0.0),
            ..RunConfig::default()
        };
        assert_eq!(field(&tiny_step).as_deref(), Some("dt_fraction"));
        let dense_series = RunConfig {
            max_time: 1000.0,
            sample_interval: Some(1e-4),
            ..RunConfig::default()
        };
        assert_eq!(field(&dense_series).as_deref(), Some("sample_interval"));
        let big_recording = RunConfig {
            nodes: 20_000,
            max_time: 1000.0,
            record: true,
            record_interval: Some(1e-9),
            ..RunConfig::default()
        };
        assert_eq!(field(&big_recording).as_deref(), Some("record_interval"));
        let e = RunCost::estimate(&tiny_step)
            .check(&tiny_step, &limits)
            .unwrap_err();
        assert!(e.message.contains("(--max-steps)"), "{e}");
        assert!(e.message.len() < 120, "{e}");
    }

    #[test]
    fn a_zero_step_counts_as_unbounded() {
        let cfg = RunConfig::default();
        let c = RunCost::with_step(&cfg, 0.0, cfg.nodes);
        assert_eq!(c.steps, u64::MAX);
        assert!(c.check(&cfg, &CostLimits::default()).is_err());
    }
}
