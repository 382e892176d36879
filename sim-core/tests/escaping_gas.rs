//! The escaping gas (`escape_fraction`): the pressure drops to zero once the torn triangles'
//! rest area passes the fraction of the shell's area, the ledger still closes, the run stops
//! by itself, and the field is checked.

use sim_core::config::{Loading, RunConfig};
use sim_core::geometry::Mesh;
use sim_core::load::{Load, Pressure, TriangleTable};
use sim_core::{RunControl, Simulation, StopReason};

fn escaping(nodes: usize, ratio: f64, fraction: Option<f64>) -> RunConfig {
    let mut loading = Loading::pressure(ratio);
    if let Loading::Pressure {
        escape_fraction, ..
    } = &mut loading
    {
        *escape_fraction = fraction;
    }
    RunConfig {
        nodes,
        loading,
        ..RunConfig::default()
    }
}

/// On the load alone: the pressure stays while the open area is at most f A and is zero from
/// the first break that takes it past.
#[test]
fn the_gas_escapes_when_the_open_area_passes_the_fraction() {
    let mesh = Mesh::generate(2000, 1.0, Default::default(), 0.5, 3).unwrap();
    let table = TriangleTable::new(&mesh, Default::default(), &vec![0.02; mesh.bonds.len()]);
    let area: f64 = table.closed_area.iter().sum();
    let fraction = 0.01;
    let mut load = Pressure::new(1e5, table, false).escaping_at(fraction * area);
    let mut bond = 0;
    while load.open_area + 1e-300 <= fraction * area {
        assert_eq!(load.pressure, 1e5, "open {} of {}", load.open_area, area);
        assert!(!load.escaped);
        load.bond_broken(bond, &mesh);
        bond += 1;
    }
    assert!(load.escaped && load.pressure == 0.0);
    // Each bond opens at most its two triangles, so the drop came at the break that passed f A.
    let last_two: f64 = mesh.bond_triangles[bond - 1]
        .iter()
        .map(|&t| load.triangles.closed_area[t as usize])
        .sum();
    assert_eq!(last_two, 0.0);
    assert!(
        bond > 10,
        "{bond} breaks: the test must open the area step by step"
    );
    load.elapse(1e-3);
    assert_eq!(load.pressure, 0.0, "an escaped gas does not come back");
}

/// A whole run above the burst pressure: the sealed gas tears on to the time limit, the
/// escaping one drops at a reported time, does less work, closes its ledger and stops by
/// itself.
#[test]
fn an_escaping_gas_ends_the_run() {
    let run = |cfg: &RunConfig| {
        let mut sim = Simulation::new(cfg).unwrap();
        let s = sim.run(&mut [], &RunControl::default());
        (s, sim.last_scalars().work)
    };
    let mut cfg = escaping(3000, 0.6, None);
    cfg.max_time = 20.0;
    cfg.quiet_time = 2.0;
    cfg.damping = 0.1;
    let (sealed, sealed_work) = run(&cfg);
    cfg.loading = escaping(3000, 0.6, Some(0.05)).loading;
    let (escaped, escaped_work) = run(&cfg);
    assert_eq!(sealed.load.escape_time, None);
    let t = escaped.load.escape_time.expect("the gas must escape");
    assert!(t > 0.0 && t < 5.0, "escape at {t} R/c");
    assert_eq!(escaped.load.final_pressure_ratio, 0.0);
    assert!(
        escaped_work < sealed_work,
        "{escaped_work} against {sealed_work}"
    );
    assert!(
        escaped.energy.relative_residual < 1e-3,
        "residual {:e}",
        escaped.energy.relative_residual
    );
    assert_eq!(sealed.stop_reason, StopReason::TimeLimit);
    assert_ne!(
        escaped.stop_reason,
        StopReason::TimeLimit,
        "{} broken, escape at {t}",
        escaped.broken_bonds
    );
    assert!(escaped.sim_time_natural < 20.0);
    let json = serde_json::to_value(&escaped).unwrap();
    assert!(json["load"]["escape_time"].as_f64().is_some());
    assert!(serde_json::to_value(&sealed).unwrap()["load"]
        .get("escape_time")
        .is_none());
}

/// Outside (0, 1] the field is named with its range; left out when not set.
#[test]
fn escape_fraction_is_checked_and_left_out_when_unset() {
    for bad in ["0", "-0.1", "1.5"] {
        let text = format!(
            r#"{{"loading":{{"kind":"pressure","pressure_ratio":0.2,"escape_fraction":{bad}}}}}"#
        );
        let e = RunConfig::from_json(&text).unwrap_err();
        assert_eq!(e.field, "loading.escape_fraction", "{bad}: {e}");
        assert!(e.message.contains("(0, 1]"), "{bad}: {e}");
    }
    let sealed = serde_json::to_string(&escaping(100, 0.2, None).loading).unwrap();
    assert!(!sealed.contains("escape_fraction"), "{sealed}");
    let set = serde_json::to_value(escaping(100, 0.2, Some(0.1)).loading).unwrap();
    assert_eq!(set["escape_fraction"], 0.1);
}
