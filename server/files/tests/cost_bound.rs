//! Property: any config the server's path accepts (text, shape, ranges, limits, cost bound)
//! runs to its stop within the steps and series rows its exact bound promises, without a
//! panic; any config it refuses names a field with a short message. Random configs mix every
//! field with values from the edges of f64 (1e-320, 1e300, negatives) and from its range.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde_json::{json, Map, Value};
use shellfrag_files::config::{load_config, Limits};
use shellfrag_files::cost::{CostLimits, RunCost};
use sim_core::{RunControl, Simulation};

/// Every number field with a range of ordinary values inside its allowed range.
const NUMBER_FIELDS: [(&str, f64, f64); 19] = [
    ("min_separation", 0.0, 0.8),
    ("radius", 0.1, 10.0),
    ("thickness", 1e-3, 0.1),
    ("young", 1e-3, 1e12),
    ("density", 1e-3, 1e4),
    ("breaking_strain", 1e-3, 0.5),
    ("breaking_strain_spread", 0.0, 0.99),
    ("poisson_ratio", 0.0, 0.49),
    ("weibull_shape", 1.0, 100.0),
    ("softening", 0.0, 1.0),
    ("damping", 0.0, 1.0),
    ("rotational_damping", 0.0, 1.0),
    ("fragment_damping", 0.0, 10.0),
    ("dt_fraction", 1e-4, 2.0),
    ("max_time", 0.01, 100.0),
    ("quiet_time", 0.01, 100.0),
    ("relax_fraction", 1e-3, 1.0),
    ("sample_interval", 1e-6, 10.0),
    ("record_interval", 1e-6, 10.0),
];

/// Mostly (4 in 5) an ordinary value in [lo, hi), otherwise one from the edges of f64.
fn value(rng: &mut Pcg64, lo: f64, hi: f64) -> f64 {
    if rng.random_range(0..5) < 4 {
        return rng.random_range(lo..hi);
    }
    match rng.random_range(0..5) {
        0 => 0.0,
        1 => 1e-320,
        2 => 1e300,
        3 => -1.0,
        // Any finite f64 (JSON numbers are finite).
        _ => loop {
            let x = f64::from_bits(rng.random::<u64>());
            if x.is_finite() {
                break x;
            }
        },
    }
}

/// A random config: up to 7 number fields, placement, bond model and one of three loadings.
fn config(rng: &mut Pcg64) -> Value {
    let mut m = Map::new();
    m.insert("nodes".into(), json!(rng.random_range(0usize..80)));
    m.insert("seed".into(), json!(rng.random::<u8>()));
    let placement = ["poisson_disk", "uniform"][rng.random_range(0..2)];
    m.insert("placement".into(), json!(placement));
    m.insert(
        "bond_model".into(),
        json!(["spring", "beam"][rng.random_range(0..2)]),
    );
    let loading = match rng.random_range(0..3) {
        0 => json!({"kind": "impact", "energy_ratio": value(rng, 0.0, 4.0)}),
        1 => json!({"kind": "impact", "velocity": value(rng, 0.0, 10.0)}),
        _ => json!({"kind": "pressure", "pressure_ratio": value(rng, 0.0, 4.0)}),
    };
    m.insert("loading".into(), loading);
    for _ in 0..rng.random_range(0..8) {
        let (name, lo, hi) = NUMBER_FIELDS[rng.random_range(0..NUMBER_FIELDS.len())];
        m.insert(name.into(), json!(value(rng, lo, hi)));
    }
    Value::Object(m)
}

const LIMITS: CostLimits = CostLimits {
    max_steps: 3000,
    max_series_rows: 3000,
    max_recording_bytes: 1 << 20,
};

/// 256 random configs from a fixed seed (a failure names its case and config, so it can be
/// replayed).
#[test]
fn an_accepted_config_ends_within_its_bound_and_a_refused_one_names_its_field() {
    let limits = Limits {
        max_nodes: Some(80),
        max_time: Some(1000.0),
        cost: Some(LIMITS),
    };
    let mut rng = Pcg64::seed_from_u64(16);
    for case in 0..256 {
        let cfg = config(&mut rng);
        match load_config(&cfg.to_string(), &[], &limits) {
            Err(e) => {
                assert!(!e.field().is_empty(), "case {case}: {cfg}");
                assert!(e.message().len() < 200, "case {case}: {e}");
            }
            Ok(run) => {
                let Ok(mut sim) = Simulation::new(&run) else {
                    continue;
                };
                let exact = RunCost::with_step(&run, sim.dt(), sim.mesh().n_nodes());
                if exact.check(&run, &LIMITS).is_err() {
                    continue; // the server fails such a run before its first step
                }
                let summary = sim.run(&mut [], &RunControl::default());
                assert!(
                    summary.steps <= exact.steps,
                    "case {case} {cfg}: {} > {exact:?}",
                    summary.steps
                );
                assert!(
                    sim.series().len() as u64 <= exact.series_rows,
                    "case {case}: {cfg}"
                );
            }
        }
    }
}
