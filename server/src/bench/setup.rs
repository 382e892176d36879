//! What the benches share: thread pools, the impact scene, a timer.

use crate::error::CliError;
use sim_core::config::{Loading, RunConfig};
use std::time::Instant;

pub fn pool(threads: usize) -> Result<rayon::ThreadPool, CliError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::failure(e.to_string()))
}

/// Impact at E0/E* = `energy_ratio` on `nodes` nodes, the defaults otherwise.
pub fn impact_run(nodes: usize, energy_ratio: f64) -> RunConfig {
    RunConfig {
        nodes,
        loading: Loading::impact(energy_ratio),
        ..RunConfig::default()
    }
}

/// Best time of `f` over `repeat` rounds of `inner` calls, per call.
pub fn time_per_call(repeat: usize, inner: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        for _ in 0..inner {
            f();
        }
        best = best.min(t0.elapsed().as_secs_f64() / inner as f64);
    }
    best
}
