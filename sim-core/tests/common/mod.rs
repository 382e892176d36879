//! Helpers shared by the integration tests.
#![allow(dead_code)] // each test file uses a part

use sim_core::config::Loading;

pub fn impact_load(energy_ratio: f64) -> Loading {
    Loading::Impact {
        velocity: None,
        energy_ratio: Some(energy_ratio),
    }
}

pub fn pressure_load(ratio: f64) -> Loading {
    Loading::Pressure {
        pressure: None,
        pressure_ratio: Some(ratio),
        pressure_split: Default::default(),
        vent: false,
    }
}

/// Runs `f` on a pool of `threads` threads.
pub fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}
