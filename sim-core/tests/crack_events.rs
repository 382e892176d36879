//! Crack events on a breaking run: their counts agree with the final state's fragments and
//! crack clusters, and they come in the order of the log.

use sim_core::config::{BondModel, CrossSection, Loading, RunConfig};
use sim_core::crack_events::EventKind;
use sim_core::Simulation;

#[test]
fn a_breaking_runs_events_add_up_to_its_fragments_and_cracks() {
    let cfg = RunConfig {
        nodes: 2000,
        bond_model: BondModel::Beam,
        cross_section: CrossSection::Triangles,
        thickness: 0.02,
        breaking_strain: 0.02,
        damping: 0.05,
        rotational_damping: 0.3,
        dt_fraction: 0.2,
        max_time: 8.0,
        loading: Loading::impact(0.3),
        ..RunConfig::default()
    };
    let mut sim = Simulation::new(&cfg).unwrap();
    let s = sim.run(&mut [], &Default::default());
    let events = sim.crack_events();
    let c = s.events;
    assert!(
        s.broken_bonds > 200 && s.n_fragments > 5,
        "{} broken, {} fragments",
        s.broken_bonds,
        s.n_fragments
    );
    assert_eq!(c.nucleations + c.growths + c.mergers, s.broken_bonds);
    assert_eq!(c.separations, s.n_fragments as u64 - 1);
    assert_eq!(c.nucleations - c.mergers, s.cracks.clusters);
    assert!(c.growths > c.nucleations, "cracks grow: {c:?}");
    assert!(events.windows(2).all(|w| w[0].time <= w[1].time));
    // A separation splits one piece in two: the first split is of the whole shell, every
    // later one of a piece no heavier than it.
    let total = sim.model.total_mass();
    let splits: Vec<(f64, f64)> = events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::Separation { mass, rest } => Some((mass, rest)),
            _ => None,
        })
        .collect();
    assert!(((splits[0].0 + splits[0].1) / total - 1.0).abs() < 1e-9);
    assert!(splits
        .iter()
        .all(|&(m, r)| m > 0.0 && m <= r && m + r <= total * (1.0 + 1e-9)));
}
