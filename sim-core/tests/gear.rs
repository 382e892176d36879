//! Gear's fifth-order predictor-corrector on the shell, against velocity Verlet and invariants.

mod common;

use sim_core::config::{Integrator, Loading, RunConfig};
use sim_core::{RunControl, Simulation};

fn cfg(nodes: usize, loading: Loading, integrator: Integrator, dt_fraction: f64) -> RunConfig {
    RunConfig {
        nodes,
        loading,
        integrator,
        dt_fraction,
        ..RunConfig::default()
    }
}

use common::on_threads;

/// Largest |kinetic + elastic - work - E(0)| over `steps` diagnostic steps, relative to E(0)
/// (or the largest of the terms); no bond may break.
fn max_energy_error(c: &RunConfig, steps: usize) -> f64 {
    let mut sim = Simulation::new(c).unwrap();
    let (mut worst, mut scale, mut e0) = (0.0f64, 0.0f64, None);
    for _ in 0..steps {
        sim.advance(true);
        let s = sim.last_scalars();
        let e = s.kinetic + s.elastic - s.work;
        scale = scale.max(s.kinetic + s.elastic).max(s.work.abs());
        assert!(sim.broken_log().is_empty());
        worst = worst.max((e - *e0.get_or_insert(e)).abs());
    }
    worst / scale
}

fn energy_errors(loading: &Loading) -> [f64; 4] {
    let err = |integrator, dtf: f64| {
        let c = cfg(1500, loading.clone(), integrator, dtf);
        max_energy_error(&c, (800.0 * 0.2 / dtf) as usize)
    };
    [
        err(Integrator::Gear, 0.2),
        err(Integrator::Gear, 0.1),
        err(Integrator::VelocityVerlet, 0.2),
        err(Integrator::VelocityVerlet, 0.1),
    ]
}

#[test]
fn gear_conserves_energy_at_fourth_order_where_verlet_is_second() {
    // Breathing at 0.05 E*: no bond breaks, no work.
    let [g2, g1, v2, v1] = energy_errors(&Loading::impact(0.05));
    assert!((3.0..5.5).contains(&(v2 / v1)), "Verlet {v2:e} -> {v1:e}");
    assert!(g2 / g1 > 10.0, "Gear {g2:e} -> {g1:e}, ratio {}", g2 / g1);
    assert!(
        g2 < 1e-3 * v2,
        "Gear {g2:e} against Verlet {v2:e} at dt 0.2"
    );
}

#[test]
fn under_pressure_the_work_sum_limits_both_integrators_to_second_order() {
    // The ledger's work is a trapezoid sum of F . v dt: second order for any integrator, so
    // the balance converges as dt^2 for Gear too (and is no worse than Verlet's).
    let [g2, g1, v2, v1] = energy_errors(&Loading::pressure(0.15));
    assert!((3.0..5.5).contains(&(v2 / v1)), "Verlet {v2:e} -> {v1:e}");
    assert!((3.0..5.5).contains(&(g2 / g1)), "Gear {g2:e} -> {g1:e}");
    assert!(g2 <= 1.1 * v2, "Gear {g2:e} against Verlet {v2:e}");
}

#[test]
fn gear_results_do_not_depend_on_the_thread_count() {
    let mut c = cfg(6000, Loading::pressure(0.8), Integrator::Gear, 0.2);
    c.damping = 0.05;
    c.max_time = 8.0;
    let run = |threads: usize| {
        on_threads(threads, || {
            let mut sim = Simulation::new(&c).unwrap();
            let s = sim.run(&mut [], &RunControl::default());
            (s.broken_bonds, s.fragment_masses, sim.positions().to_vec())
        })
    };
    let (b1, m1, x1) = run(1);
    let (b2, m2, x2) = run(2);
    assert!(b1 > 1000, "only {b1} bonds broke");
    assert_eq!((b1, &m1), (b2, &m2));
    assert!(x1
        .iter()
        .zip(&x2)
        .all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)));
}
