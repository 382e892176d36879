//! Crack-tip speeds with a known answer: a notch cut into the paper's beam shell under an
//! internal pressure below the intact shell's breaking load grows from its tips, and brittle
//! cracks in a lattice run at a fraction of the Rayleigh speed of the network, never above it.

use sim_core::config::{Loading, RunConfig};
use sim_core::crack_events::EventKind;
use sim_core::wave_speeds::measured;
use sim_core::Simulation;

#[test]
fn a_notch_grows_at_tip_speeds_below_the_rayleigh_speed() {
    let paper: RunConfig =
        serde_json::from_str(include_str!("../../configs/paper-impact.json")).unwrap();
    let cfg = RunConfig {
        nodes: 4000,
        max_time: 6.0,
        loading: Loading::pressure(NOTCH_LOAD),
        ..paper
    };
    let mut sim = Simulation::new(&cfg).unwrap();
    // A meridional slit 0.4 R long across the equator at phi = 0: the bonds crossing y = 0
    // there, from south to north.
    let mesh = sim.mesh().clone();
    let p = |i: u32| mesh.positions[i as usize];
    let mut slit: Vec<(f64, u32)> = (0..mesh.bonds.len() as u32)
        .filter_map(|b| {
            let [i, j] = mesh.bonds[b as usize];
            let (a, c) = (p(i), p(j));
            let z = 0.5 * (a[2] + c[2]);
            let on = (a[1] > 0.0) != (c[1] > 0.0) && a[0] + c[0] > 0.0 && z.abs() < 0.2;
            on.then_some((z, b))
        })
        .collect();
    slit.sort_by(|a, b| a.0.total_cmp(&b.0));
    let notch: Vec<u32> = slit.iter().map(|s| s.1).collect();
    sim.cut(&notch);
    let summary = sim.run(&mut [], &Default::default());
    let events = sim.crack_events();
    let c = sim.cfg.natural_units().wave_speed;
    let c_r = measured(&cfg).unwrap().rayleigh * c;
    // The notch is one crack, its id the first cut's; its growth afterwards comes from its tips.
    let grown: Vec<f64> = events
        .iter()
        .filter(|e| e.crack == 0 && e.time > 0.0 && e.kind == EventKind::Growth)
        .filter_map(|e| e.tip_speed)
        .collect();
    let later = summary.broken_bonds as usize - notch.len();
    assert!(
        grown.len() >= 20,
        "{} tip speeds of {later} later breaks",
        grown.len()
    );
    assert!(grown.iter().all(|v| v.is_finite() && *v > 0.0));
    let mut sorted = grown.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2] / c_r;
    let max = sorted[sorted.len() - 1] / c_r;
    // Measured: 125 later breaks, 56 tip speeds, median 0.72 c_R, max 0.83 c_R (the slowest,
    // about 0.3 c_R, are the first window of the run, which counts the tip's wait).
    assert!((0.3..0.95).contains(&median), "median {median} c_R");
    assert!(max < 1.0, "max {max} c_R");
    let stats = summary.cracks.tip_speed.expect("tip speeds in the summary");
    assert!(stats.max_over_c_r.unwrap() >= max * 0.999);
}

/// The pressure (units of P*): below the intact shell's breaking load (about 0.17 P*); the
/// notch grows at 0.12 P* and above (median 0.57, 0.72, 0.75 c_R at 0.12, 0.14, 0.16 P*).
const NOTCH_LOAD: f64 = 0.14;
