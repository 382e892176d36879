//! The energy budget of fragments (`sim_core::sleep`): its parts against cases with known
//! answers, and the claim it serves: a fragment whose budget stays below the least breaking
//! energy of its bonds never breaks again.

use glam::DVec3;
use sim_core::config::{BondModel, CrossSection, Loading, RunConfig};
use sim_core::Simulation;

/// configs/paper-impact.json's crack-forming beams at a small N.
fn paper(nodes: usize, energy_ratio: f64) -> RunConfig {
    RunConfig {
        nodes,
        bond_model: BondModel::Beam,
        cross_section: CrossSection::Triangles,
        thickness: 0.02,
        breaking_strain: 0.02,
        poisson_ratio: 0.3,
        damping: 0.05,
        rotational_damping: 0.3,
        fragment_damping: 0.3,
        fragment_damping_start: 15.0,
        dt_fraction: 0.2,
        max_time: 30.0,
        quiet_time: 6.0,
        relax_fraction: Some(0.005),
        loading: Loading::impact(energy_ratio),
        ..RunConfig::default()
    }
}

#[test]
fn a_shell_at_rest_has_no_budget_and_a_spinning_one_only_its_spin_release() {
    for bond_model in [BondModel::Spring, BondModel::Beam] {
        let cfg = RunConfig {
            nodes: 800,
            bond_model,
            loading: Loading::impact(0.0),
            ..RunConfig::default()
        };
        let mut sim = Simulation::new(&cfg).unwrap();
        let rest = sim.fragment_budgets();
        assert_eq!(rest.len(), 1);
        let b = &rest[0];
        assert_eq!(b.bonds as usize, sim.mesh().bonds.len());
        assert!(
            b.budget.abs() < 1e-12 * b.breaking_energy,
            "{bond_model:?}: {b:?}"
        );
        // The springs' least breaking energy is k (l0 eps_th)^2 / 2 of the weakest bond.
        if bond_model == BondModel::Spring {
            let m = &sim.model;
            let least = (0..m.stiffness.len())
                .map(|k| 0.5 * m.stiffness[k] * (m.rest_length[k] * m.breaking_strain[k]).powi(2))
                .fold(f64::INFINITY, f64::min);
            assert!((b.breaking_energy / least - 1.0).abs() < 1e-12);
        }
        // A rigid spin strains nothing and has no internal motion; what it could release
        // is less than its spin energy (lambda bounds J's largest eigenvalue from above).
        let mut sim = Simulation::new(&cfg).unwrap();
        let omega = DVec3::new(0.0, 0.0, 0.3);
        sim.set_rigid_motion(omega);
        let b = &sim.fragment_budgets()[0];
        let spin: f64 = sim
            .model
            .mass
            .iter()
            .zip(sim.positions())
            .map(|(m, x)| 0.5 * m * omega.cross(DVec3::from_array(*x)).length_squared())
            .sum();
        assert!(
            b.internal_kinetic < 1e-8 * spin && b.elastic < 1e-12 * spin,
            "{b:?}"
        );
        assert!(
            b.spin_release > 0.0 && b.spin_release < spin * 1.5,
            "{b:?} vs {spin}"
        );
    }
}

/// The claim, on a run that breaks: every fragment that once had 2 x its budget below its
/// least breaking energy kept all its bonds to the end of the run.
#[test]
fn a_fragment_whose_budget_is_below_its_breaking_energy_never_breaks() {
    let cfg = paper(2000, 0.2);
    let steps = Simulation::new(&cfg)
        .unwrap()
        .run(&mut [], &Default::default())
        .steps;
    let mut sim = Simulation::new(&cfg).unwrap();
    let tc = cfg.natural_units().transit_time;
    let stride = ((1.0 * tc / sim.dt()) as u64).max(1);
    // Per node: the time its fragment first qualified, and that fragment's id then.
    let mut slept: Vec<Option<(f64, u32)>> = vec![None; sim.mesh().n_nodes()];
    let mut qualified = 0;
    for step in 0..steps {
        sim.advance(false);
        if step % stride != 0 {
            continue;
        }
        let t = sim.time();
        let budgets = sim.fragment_budgets();
        let labels = sim.fragment_ids().to_vec();
        for b in budgets
            .iter()
            .filter(|b| b.bonds > 0 && 2.0 * b.budget < b.breaking_energy)
        {
            if slept[b.id as usize].is_none() {
                qualified += 1;
                for (i, &l) in labels.iter().enumerate() {
                    if l == b.id {
                        slept[i] = Some((t, b.id));
                    }
                }
            }
        }
    }
    assert!(
        qualified >= 3,
        "only {qualified} fragments qualified: the test checks nothing"
    );
    let mesh = sim.mesh().clone();
    let late: Vec<_> = sim
        .broken_log()
        .iter()
        .filter(|b| {
            let [i, j] = mesh.bonds[b.bond as usize].map(|k| slept[k as usize]);
            matches!((i, j), (Some((t, f)), Some((_, g))) if f == g && b.time > t)
        })
        .collect();
    assert!(
        late.is_empty(),
        "breaks inside fragments that qualified: {late:?}"
    );
}
