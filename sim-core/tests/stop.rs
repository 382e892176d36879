//! The stop rules: a quiet stop that also waits for the fragments to come to rest.

use sim_core::config::{BondModel, Loading, RunConfig};
use sim_core::{RunControl, Simulation, StopReason};

/// With relax_fraction, a run that goes quiet waits until the fragments' internal motion has
/// decayed below that fraction of the energy put in; without, it stops at the quiet time.
#[test]
fn the_relaxed_stop_waits_for_the_fragments_to_come_to_rest() {
    let base = RunConfig {
        nodes: 3000,
        bond_model: BondModel::Beam,
        damping: 0.3,
        rotational_damping: 0.3,
        quiet_time: 1.0,
        max_time: 60.0,
        loading: Loading::impact(0.4),
        ..RunConfig::default()
    };
    let quiet = Simulation::new(&base)
        .unwrap()
        .run(&mut [], &RunControl::default());
    let cfg = RunConfig {
        relax_fraction: Some(0.002),
        ..base
    };
    let relaxed = Simulation::new(&cfg)
        .unwrap()
        .run(&mut [], &RunControl::default());
    assert_eq!(quiet.stop_reason, StopReason::Relaxed);
    assert_eq!(relaxed.stop_reason, StopReason::Relaxed);
    assert!(
        quiet.internal_kinetic > 0.002 * quiet.energy.imparted,
        "the quiet stop comes while the shell still rings: {:e} of {:e}",
        quiet.internal_kinetic,
        quiet.energy.imparted
    );
    assert!(relaxed.internal_kinetic < 0.002 * relaxed.energy.imparted);
    assert!(relaxed.sim_time > quiet.sim_time);
}
