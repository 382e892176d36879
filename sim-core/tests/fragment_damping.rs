//! Fragment damping: a drag on the motion relative to each fragment's rigid motion. Checked
//! against the damped oscillator, against a rigid motion it must leave alone, and for the
//! energy ledger and thread-count independence of a fragmenting run.

mod common;

use common::on_threads;
use glam::DVec3;
use sim_core::config::{BondModel, CrossSection, Integrator, Loading, RunConfig};
use sim_core::{RunControl, Simulation, StopReason};

/// An intact spring shell breathing after a sub-critical impact (peak strain 0.22 eps_c, no
/// dashpots): with a drag of rate gamma << omega_breathing its mechanical energy decays as the
/// damped oscillator's, E(t) = E_0 exp(-gamma t) up to a ripple of relative size
/// gamma / (2 omega); without it the energy stays.
#[test]
fn breathing_decays_as_the_damped_oscillator() {
    let gamma = 0.1; // c/R; the breathing's omega is 1.41 c/R
    let t_end = 10.0;
    let run = |rate: f64| {
        let cfg = RunConfig {
            nodes: 1500,
            fragment_damping: rate,
            max_time: t_end,
            quiet_time: 100.0,
            loading: Loading::impact(0.05),
            ..RunConfig::default()
        };
        Simulation::new(&cfg)
            .unwrap()
            .run(&mut [], &RunControl::default())
    };
    let (free, damped) = (run(0.0), run(gamma));
    for s in [&free, &damped] {
        assert_eq!(s.stop_reason, StopReason::TimeLimit);
        assert_eq!(s.broken_bonds, 0, "rate {}", s.config.fragment_damping);
        assert!(
            s.energy.relative_residual < 1e-3,
            "{:e}",
            s.energy.relative_residual
        );
    }
    let mechanical = |s: &sim_core::RunSummary| s.energy.kinetic + s.energy.elastic;
    let e0 = free.energy.imparted;
    assert!((mechanical(&free) / e0 - 1.0).abs() < 1e-3);
    let ratio = mechanical(&damped) / e0;
    let expected = (-gamma * t_end).exp();
    assert!(
        (ratio / expected - 1.0).abs() < 0.05,
        "E(10 R/c)/E0 = {ratio:.4}, exp(-gamma t) = {expected:.4}"
    );
    // What left the oscillation is booked as dissipated.
    assert!((damped.energy.dissipated / e0 - (1.0 - ratio)).abs() < 2e-3);
}

/// A rigidly turning beam shell has no motion relative to its rigid motion: the drag takes
/// (almost) nothing (the slow turn's centrifugal stretch is 1e-6) and keeps its angular
/// momentum.
#[test]
fn a_rigid_turn_is_left_alone() {
    let cfg = RunConfig {
        nodes: 800,
        bond_model: BondModel::Beam,
        fragment_damping: 2.0,
        max_time: 3.0,
        quiet_time: 100.0,
        loading: Loading::impact(1e-12),
        ..RunConfig::default()
    };
    let mut sim = Simulation::new(&cfg).unwrap();
    sim.set_rigid_motion(DVec3::new(1e-3, 0.0, 0.0));
    let s = sim.run(&mut [], &RunControl::default());
    assert_eq!(s.broken_bonds, 0);
    let kinetic = s.energy.kinetic + s.energy.rotational;
    assert!(kinetic > 0.0);
    assert!(
        s.energy.dissipated < 1e-4 * kinetic,
        "the drag took {:e} of {:e}",
        s.energy.dissipated,
        kinetic
    );
}

/// The crack-forming beam model (configs/paper-impact.json's) at N = 1500, well above its
/// critical impact.
fn fragmenting_beams() -> RunConfig {
    RunConfig {
        nodes: 1500,
        bond_model: BondModel::Beam,
        cross_section: CrossSection::Triangles,
        thickness: 0.02,
        damping: 0.05,
        rotational_damping: 0.3,
        loading: Loading::impact(0.5),
        ..RunConfig::default()
    }
}

/// A fragmenting beam run with the drag: the ledger closes, the drag only removes energy, the
/// stage counter sees it, and the result does not depend on the thread count.
#[test]
fn a_fragmenting_run_balances_and_is_thread_independent() {
    let cfg = RunConfig {
        fragment_damping: 0.2,
        max_time: 4.0,
        ..fragmenting_beams()
    };
    let run = |threads: usize| {
        on_threads(threads, || {
            let mut sim = Simulation::new(&cfg).unwrap();
            let s = sim.run(&mut [], &RunControl::default());
            (s, sim.positions().to_vec())
        })
    };
    let (one, x1) = run(1);
    let (two, x2) = run(2);
    assert!(one.n_fragments > 1, "{} fragments", one.n_fragments);
    assert!(
        one.energy.relative_residual < 2e-3,
        "{:e}",
        one.energy.relative_residual
    );
    assert!(one.counters.fragment_damping_s > 0.0);
    assert_eq!(x1, x2);
    assert_eq!(one.fragment_masses, two.fragment_masses);
    // Without the drag the same run keeps more energy in motion.
    let free = Simulation::new(&RunConfig {
        fragment_damping: 0.0,
        ..cfg.clone()
    })
    .unwrap()
    .run(&mut [], &RunControl::default());
    assert!(one.energy.dissipated > free.energy.dissipated);
}

/// With a start time the run is the undamped one, bit for bit, until the drag starts, and
/// differs afterwards.
#[test]
fn before_its_start_the_drag_changes_nothing() {
    let cfg = RunConfig {
        max_time: 5.0,
        ..fragmenting_beams()
    };
    let breaks = |rate: f64| {
        let mut sim = Simulation::new(&RunConfig {
            fragment_damping: rate,
            fragment_damping_start: 1.5,
            ..cfg.clone()
        })
        .unwrap();
        sim.run(&mut [], &RunControl::default());
        sim.broken_log().to_vec()
    };
    let (free, damped) = (breaks(0.0), breaks(1.0));
    let early = |log: &[sim_core::cracks::BrokenBond]| {
        log.iter()
            .filter(|b| b.time < 1.5)
            .cloned()
            .collect::<Vec<_>>()
    };
    assert!(!early(&free).is_empty());
    assert_eq!(early(&free), early(&damped));
    assert_ne!(free, damped);
}

/// Out-of-range rates and the Gear integrator are refused, naming the field.
#[test]
fn bad_rates_are_refused() {
    for (rate, integrator) in [
        (-0.1, Integrator::VelocityVerlet),
        (11.0, Integrator::VelocityVerlet),
        (f64::NAN, Integrator::VelocityVerlet),
        (0.5, Integrator::Gear),
    ] {
        let cfg = RunConfig {
            fragment_damping: rate,
            integrator,
            ..RunConfig::default()
        };
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("fragment_damping"), "{e}");
    }
    let e = RunConfig {
        fragment_damping_start: -1.0,
        ..RunConfig::default()
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert!(e.contains("fragment_damping_start"), "{e}");
}
