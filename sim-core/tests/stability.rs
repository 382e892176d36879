//! Numerical stability under stress: too large a time step, extreme loads, tiny meshes, long runs.

use sim_core::config::{Loading, RunConfig};
use sim_core::geometry::Placement;
use sim_core::{RunControl, Simulation, StopReason};

fn cfg(nodes: usize, loading: Loading) -> RunConfig {
    RunConfig {
        nodes,
        loading,
        ..RunConfig::default()
    }
}

fn finite(s: &sim_core::RunSummary) -> bool {
    let e = &s.energy;
    [
        e.kinetic,
        e.elastic,
        e.work,
        e.released,
        e.residual,
        s.m_max_over_m_tot,
    ]
    .iter()
    .all(|x| x.is_finite())
}

#[test]
fn a_time_step_above_the_limit_is_reported_not_silent() {
    let mut c = cfg(2000, Loading::pressure(0.2));
    c.dt_fraction = 1.9;
    let mut sim = Simulation::new(&c).unwrap();
    assert!(sim.warnings().iter().any(|w| w.contains("dt_fraction")));
    let s = sim.run(&mut [], &RunControl::default());
    assert_eq!(s.stop_reason, StopReason::Diverged);
    let why = s.failure.expect("a reason");
    assert!(why.contains("step") && why.contains("dt_fraction"), "{why}");
    assert!(s.steps < 20_000);
    // The summary stays serialisable (no NaN in JSON: serde writes null for non-finite floats).
    assert!(serde_json::to_string(&s.energy).is_ok());
}

#[test]
fn extreme_loads_finish_with_tiny_fragments() {
    for load in [Loading::pressure(1000.0), Loading::impact(1e6)] {
        let mut c = cfg(5000, load.clone());
        c.max_time = 5.0;
        let s = Simulation::new(&c)
            .unwrap()
            .run(&mut [], &RunControl::default());
        assert!(finite(&s), "{load:?}: non-finite summary");
        assert_ne!(
            s.stop_reason,
            StopReason::Diverged,
            "{load:?}: {:?}",
            s.failure
        );
        assert!(
            s.m_max_over_m_tot < 0.01,
            "{load:?}: M_max/M_tot = {}",
            s.m_max_over_m_tot
        );
        assert!(
            s.energy.relative_residual < 1e-3,
            "{load:?}: residual {}",
            s.energy.relative_residual
        );
    }
}

#[test]
fn tiny_meshes_run() {
    for n in [4, 12, 50] {
        for load in [
            Loading::impact(2.0),
            Loading::pressure(2.0),
            Loading::impact(0.1),
        ] {
            let c = cfg(n, load.clone());
            let s = Simulation::new(&c)
                .unwrap()
                .run(&mut [], &RunControl::default());
            assert!(finite(&s), "N={n} {load:?}");
            assert_ne!(
                s.stop_reason,
                StopReason::Diverged,
                "N={n} {load:?}: {:?}",
                s.failure
            );
            assert_eq!(s.n_nodes, n);
        }
    }
}

#[test]
fn pure_random_placement_runs_with_a_warning() {
    let mut c = cfg(3000, Loading::impact(1.2));
    c.placement = Placement::Uniform;
    c.max_time = 4.0;
    let mut sim = Simulation::new(&c).unwrap();
    assert!(
        sim.warnings().iter().any(|w| w.contains("shortest bond")),
        "{:?}",
        sim.warnings()
    );
    let s = sim.run(&mut [], &RunControl::default());
    assert!(finite(&s));
    assert_ne!(s.stop_reason, StopReason::Diverged);
    assert!(s.energy.relative_residual < 1e-3);
}

#[test]
fn a_million_undamped_steps_keep_the_energy_bounded() {
    let mut c = cfg(100, Loading::pressure(0.15));
    c.max_time = 1e5;
    let mut sim = Simulation::new(&c).unwrap();
    let mut worst = 0.0f64;
    for step in 0..1_000_000u64 {
        let diag = step % 1000 == 0;
        sim.advance(diag);
        if diag && step > 0 {
            worst = worst.max(sim.residual().abs() / sim.imparted_energy());
        }
    }
    assert!(worst < 1e-3, "relative residual reached {worst:e}");
}

#[test]
fn cancellation_stops_the_run() {
    let c = cfg(3000, Loading::impact(0.2));
    let control = RunControl::default();
    control
        .cancel
        .store(true, std::sync::atomic::Ordering::Relaxed);
    let s = Simulation::new(&c).unwrap().run(&mut [], &control);
    assert_eq!(s.stop_reason, StopReason::Cancelled);
    assert!(s.steps <= 2);
}

#[test]
fn a_run_without_load_relaxes_instead_of_diverging() {
    for load in [Loading::impact(0.0), Loading::pressure(0.0)] {
        let s = Simulation::new(&cfg(1000, load.clone()))
            .unwrap()
            .run(&mut [], &RunControl::default());
        assert_eq!(
            s.stop_reason,
            StopReason::Relaxed,
            "{load:?}: {:?}",
            s.failure
        );
        assert_eq!(s.broken_bonds, 0);
    }
}
