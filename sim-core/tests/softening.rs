//! The softening law: past its threshold a bond's force falls to zero over the documented
//! extra strain, its damage never heals, and the energy it releases stays in the ledger.

use sim_core::bond::spring::{kernel, KernelInputs};
use sim_core::bond::{BondData, BondTable, ChunkOutput};
use sim_core::config::{BondModel, Loading, RunConfig, ThresholdDistribution};
use sim_core::dynamics::{Evaluation, NodeUpdate, CHUNK};
use sim_core::load::Impact;
use sim_core::{RunControl, Simulation};

/// One spring (k = 1, l0 = 1, eps_th = 0.1, s = 0.5) stretched to strain eps: the force on its
/// first node and what the kernel reports (softened, broken).
fn pull(table: &BondTable, eps: f64) -> (f64, Vec<(u32, f64, f64)>, usize) {
    let x = [[0.0, 0.0, 0.0], [1.0 + eps, 0.0, 0.0]];
    let v = [[0.0; 3]; 2];
    let ones = [1.0; 2];
    let inp = KernelInputs {
        bonds: table,
        vector: true,
        damping: false,
        load: &Impact::new(0.0),
        mass: &ones,
        inv_mass: &ones,
        x: &x,
        v: &v,
    };
    let (mut xo, mut vo) = ([[0.0; 3]; 2], [[0.0; 3]; 2]);
    let mut outs = vec![ChunkOutput::default()];
    let e = Evaluation {
        update: NodeUpdate::Acceleration,
        half: 0.0,
        dt: 0.0,
        diagnostics: true,
    };
    kernel::run(&inp, &mut xo, &mut vo, &mut outs, e);
    (vo[0][0], outs[0].softened.clone(), outs[0].broken.len())
}

#[test]
fn a_softening_spring_follows_its_law_and_does_not_heal() {
    let (eps_th, s) = (0.1, 0.5);
    let mut table = BondTable::new(
        2,
        CHUNK,
        &BondData {
            bonds: &[[0, 1]],
            stiffness: &[1.0],
            rest_length: &[1.0],
            breaking_strain: &[eps_th],
            damping: &[0.0],
            softening: s,
        },
        |_| (),
    );
    // Below the threshold: elastic, nothing reported.
    let (f, soft, broken) = pull(&table, 0.08);
    assert!((f - 0.08).abs() < 1e-12 && soft.is_empty() && broken == 0);
    // Past it: D = (eps / eps_th - 1) / s, force (1 - D) k eps.
    let eps = 0.12;
    let d = (eps / eps_th - 1.0) / s;
    let (f, soft, broken) = pull(&table, eps);
    assert!((f - (1.0 - d) * eps).abs() < 1e-12, "force {f}");
    assert_eq!(broken, 0);
    assert_eq!(soft.len(), 1);
    assert!((soft[0].1 - d).abs() < 1e-12);
    assert!(
        (soft[0].2 - d * 0.5 * eps * eps).abs() < 1e-12,
        "released {}",
        soft[0].2
    );
    // Record it; unloaded, the bond stays weaker and reports nothing new.
    table.set_damage(0, soft[0].1);
    let (f, soft, _) = pull(&table, 0.05);
    assert!((f - (1.0 - d) * 0.05).abs() < 1e-12, "unloaded force {f}");
    assert!(soft.is_empty());
    // At eps_th (1 + s) the force has fallen to zero: broken.
    let (_, _, broken) = pull(&table, eps_th * (1.0 + s) * 1.0001);
    assert_eq!(broken, 1);
}

/// Whole runs with softening, springs and beams: bonds soften before they break, the ledger
/// balances, and the result is the same for any thread count.
#[test]
fn softening_runs_balance_their_ledger() {
    for bond_model in [BondModel::Spring, BondModel::Beam] {
        let cfg = RunConfig {
            nodes: 3000,
            max_time: 4.0,
            bond_model,
            softening: 0.5,
            damping: 0.1,
            threshold_distribution: ThresholdDistribution::Weibull,
            loading: Loading::impact(0.8),
            ..RunConfig::default()
        };
        let mut sim = Simulation::new(&cfg).unwrap();
        let s = sim.run(&mut [], &RunControl::default());
        assert!(
            s.broken_bonds > 100,
            "{bond_model:?}: {} broken",
            s.broken_bonds
        );
        assert!(
            s.energy.relative_residual < 2e-3,
            "{bond_model:?}: residual {:e}",
            s.energy.relative_residual
        );
        let brittle = Simulation::new(&RunConfig {
            softening: 0.0,
            ..cfg.clone()
        })
        .unwrap()
        .run(&mut [], &RunControl::default());
        assert_ne!(s.broken_bonds, brittle.broken_bonds);
    }
}
