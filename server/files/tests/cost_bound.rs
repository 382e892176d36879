//! Property: any config the server's path accepts (text, shape, ranges, limits, cost bound)
//! runs to its stop within the steps and series rows its exact bound promises, without a
//! panic; any config it refuses names a field with a short message. Random configs mix every
//! field with values from the edges of f64 (1e-320, 1e300, negatives) and from its range.

use proptest::prelude::*;
use serde_json::{json, Map, Value};
use shellfrag_files::config::{load_config, Limits};
use shellfrag_files::cost::{CostLimits, RunCost};
use sim_core::{RunControl, Simulation};

/// Every number field with a range of ordinary values inside its allowed range.
const NUMBER_FIELDS: [(&str, f64, f64); 18] = [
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
    ("dt_fraction", 1e-4, 2.0),
    ("max_time", 0.01, 100.0),
    ("quiet_time", 0.01, 100.0),
    ("relax_fraction", 1e-3, 1.0),
    ("sample_interval", 1e-6, 10.0),
    ("record_interval", 1e-6, 10.0),
];

/// Mostly an ordinary value of the field, sometimes one from the edges of f64.
fn value(field: usize) -> impl Strategy<Value = f64> {
    let (_, lo, hi) = NUMBER_FIELDS[field];
    prop_oneof![4 => lo..hi, 1 => edge()]
}

fn edge() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(1e-320),
        Just(1e300),
        Just(-1.0),
        any::<f64>().prop_filter("JSON numbers are finite", |x| x.is_finite()),
    ]
}

fn config() -> impl Strategy<Value = Value> {
    let field = (0..NUMBER_FIELDS.len()).prop_flat_map(|k| (Just(k), value(k)));
    let fields = proptest::collection::vec(field, 0..8);
    let placement = prop_oneof![Just("poisson_disk"), Just("uniform")];
    let bond_model = prop_oneof![Just("spring"), Just("beam")];
    let loading = prop_oneof![
        prop_oneof![4 => 0.0..4.0f64, 1 => edge()]
            .prop_map(|e| json!({"kind": "impact", "energy_ratio": e})),
        prop_oneof![4 => 0.0..10.0f64, 1 => edge()]
            .prop_map(|v| json!({"kind": "impact", "velocity": v})),
        prop_oneof![4 => 0.0..4.0f64, 1 => edge()]
            .prop_map(|r| json!({"kind": "pressure", "pressure_ratio": r})),
    ];
    (
        0usize..80,
        fields,
        placement,
        bond_model,
        loading,
        any::<u8>(),
    )
        .prop_map(|(nodes, fields, placement, bond_model, loading, seed)| {
            let mut m = Map::new();
            m.insert("nodes".into(), json!(nodes));
            m.insert("seed".into(), json!(seed));
            m.insert("placement".into(), json!(placement));
            m.insert("bond_model".into(), json!(bond_model));
            m.insert("loading".into(), loading);
            for (k, x) in fields {
                m.insert(NUMBER_FIELDS[k].0.into(), json!(x));
            }
            Value::Object(m)
        })
}

const LIMITS: CostLimits = CostLimits {
    max_steps: 3000,
    max_series_rows: 3000,
    max_recording_bytes: 1 << 20,
};

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn an_accepted_config_ends_within_its_bound_and_a_refused_one_names_its_field(cfg in config()) {
        let limits = Limits {
            max_nodes: Some(80),
            max_time: Some(1000.0),
            cost: Some(LIMITS),
        };
        match load_config(&cfg.to_string(), &[], &limits) {
            Err(e) => {
                prop_assert!(!e.field().is_empty());
                prop_assert!(e.message().len() < 200, "{}", e);
            }
            Ok(cfg) => {
                let Ok(mut sim) = Simulation::new(&cfg) else {
                    return Ok(());
                };
                let exact = RunCost::with_step(&cfg, sim.dt(), sim.mesh().n_nodes());
                if exact.check(&cfg, &LIMITS).is_err() {
                    return Ok(()); // the server fails such a run before its first step
                }
                let summary = sim.run(&mut [], &RunControl::default());
                prop_assert!(summary.steps <= exact.steps, "{} > {:?}", summary.steps, exact);
                prop_assert!(sim.series().len() as u64 <= exact.series_rows);
            }
        }
    }
}
