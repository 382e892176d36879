//! Validation of the beam elements against beam theory, and of the rotating network's
//! invariants (energy, thread count, rigid rotation).

mod common;

use common::{assert_refused, on_threads};
use glam::{DMat3, DQuat, DVec3};
use sim_core::bond::{BeamEntry, BeamForces, BondTable, ChunkOutput, Network};
use sim_core::config::{BendingRule, BondModel, Loading, RunConfig, ThresholdDistribution};
use sim_core::dynamics::{Evaluation, ForceField, State, CHUNK};
use sim_core::geometry::Mesh;
use sim_core::integrator::{Integrator, VelocityVerlet};
use sim_core::load::{AnyLoad, Impact};
use sim_core::model::Model;
use sim_core::observables::oscillation_period;
use sim_core::{RunControl, Simulation};
use std::sync::Arc;

/// A straight chain of `n_el` beams along x at height z = 1 (so the shell normal of every
/// bond is z), total length `len`, width `w` (along y) and thickness `h` (along z). Node 0
/// has a huge mass and inertia: it is clamped.
fn chain(n_el: usize, len: f64, w: f64, h: f64) -> (Model, BondTable<BeamEntry>, RunConfig) {
    let cfg = RunConfig {
        breaking_strain: 0.5,
        bending_threshold: Some(1.0),
        ..RunConfig::default()
    };
    chain_with(n_el, len, w, h, cfg)
}

/// [`chain`] with the material of `cfg` (its bond model and thickness are the chain's).
fn chain_with(
    n_el: usize,
    len: f64,
    w: f64,
    h: f64,
    cfg: RunConfig,
) -> (Model, BondTable<BeamEntry>, RunConfig) {
    let l = len / n_el as f64;
    let positions: Vec<[f64; 3]> = (0..=n_el).map(|k| [k as f64 * l, 0.0, 1.0]).collect();
    let mut cell_areas = vec![w * l; n_el + 1];
    cell_areas[n_el] = 0.5 * w * l;
    cell_areas[0] = 1e12;
    let mesh = Mesh {
        radius: 1.0,
        positions,
        triangles: vec![],
        bonds: (0..n_el as u32).map(|k| [k, k + 1]).collect(),
        bond_triangles: vec![[0, 0]; n_el],
        cell_areas,
        dual_lengths: vec![w; n_el],
        circumcentres: vec![],
        fractions: vec![],
    };
    let cfg = RunConfig {
        bond_model: BondModel::Beam,
        thickness: h,
        ..cfg
    };
    let model = Model::new(Arc::new(mesh), &cfg);
    let bonds = table(&model);
    (model, bonds, cfg)
}

fn table(model: &Model) -> BondTable<BeamEntry> {
    let network = Network::new(
        model.mesh.n_nodes(),
        CHUNK,
        &model.bond_data(0.0),
        Some((model.beams.as_ref().unwrap(), &model.bending_threshold)),
    );
    let Network::Beams(table) = network else {
        unreachable!("sections given: a beam table")
    };
    table
}

/// Forces and torques of the beams on every node at the given positions and orientations.
fn loads(
    model: &Model,
    bonds: &BondTable<BeamEntry>,
    x: Vec<[f64; 3]>,
    q: &[DQuat],
) -> Vec<(DVec3, DVec3)> {
    let n = x.len();
    let (st, _) = evaluate(model, bonds, x, q);
    let inertia = &model.beams.as_ref().unwrap().inertia;
    let rot = st.rot.as_ref().unwrap();
    (0..n)
        .map(|i| {
            (
                DVec3::from_array(st.v_work[i]) * model.mass[i],
                rot.w_work[i] * inertia[i],
            )
        })
        .collect()
}

/// One force evaluation of the beams at the given positions and orientations, from rest with
/// a unit kick: the state after it (velocities F / m and tau / I) and the chunks' outputs.
fn evaluate(
    model: &Model,
    bonds: &BondTable<BeamEntry>,
    x: Vec<[f64; 3]>,
    q: &[DQuat],
) -> (State, Vec<ChunkOutput>) {
    let n = x.len();
    let mut st = State::new(x, vec![[0.0; 3]; n], true);
    let rot = st.rot.as_mut().unwrap();
    rot.q.copy_from_slice(q);
    for (m, q) in rot.m.iter_mut().zip(q) {
        *m = DMat3::from_quat(*q);
    }
    let load = AnyLoad::Impact(Impact::new(0.0));
    let mut outs = vec![ChunkOutput::default(); n.div_ceil(CHUNK)];
    let mut forces = BeamForces {
        bonds,
        load: &load,
        mass: &model.mass,
        inv_mass: &model.inv_mass,
        sections: model.beams.as_ref().unwrap(),
        outs: &mut outs,
        damping: false,
        vector: true,
    };
    // With v = 0 and one unit kick, the new velocities are F / m and tau / I.
    forces.evaluate(&mut st, Evaluation::unit_kick());
    (st, outs)
}

/// `bending_threshold_rule: "surface_strain"`: a single beam, unstretched, with one end turned
/// against the chord, holds just below theta_th = eps_c l / h (of the sine of the angle, as the
/// rule measures it) and breaks just above, where the fixed default 2 eps_c would have broken
/// it long before.
#[test]
fn the_surface_strain_rule_breaks_a_bent_beam_at_eps_c_l_over_h() {
    let (len, w, h, eps_c) = (0.1, 0.05, 0.01, 0.02);
    let cfg = RunConfig {
        breaking_strain: eps_c,
        bending_threshold_rule: BendingRule::SurfaceStrain,
        ..RunConfig::default()
    };
    let (model, bonds, _) = chain_with(1, len, w, h, cfg);
    let theta = eps_c * len / h;
    assert_eq!(model.bending_threshold, vec![theta]);
    assert!(theta > 2.0 * eps_c);
    let x = model.mesh.positions.clone();
    let broken = |sine: f64| {
        let q = [
            DQuat::IDENTITY,
            DQuat::from_axis_angle(DVec3::Y, sine.asin()),
        ];
        let (_, outs) = evaluate(&model, &bonds, x.clone(), &q);
        outs.iter().map(|o| o.broken.len()).sum::<usize>()
    };
    assert_eq!(broken(2.0 * eps_c), 0);
    assert_eq!(broken(theta * (1.0 - 1e-9)), 0);
    assert_eq!(broken(theta * (1.0 + 1e-9)), 1);
}

/// The surface-strain rule needs beams and no fixed angle beside it.
#[test]
fn the_bending_rule_refuses_what_makes_no_sense() {
    let rule = |rest: &str| format!(r#"{{"bending_threshold_rule":"surface_strain",{rest}}}"#);
    let beam = r#""bond_model":"beam""#;
    assert_refused(
        &rule(&format!(r#"{beam},"bending_threshold":0.04"#)),
        "bending_threshold",
        "null",
    );
    assert_refused(
        &rule(r#""bond_model":"spring""#),
        "bending_threshold_rule",
        "\"beam\"",
    );
    assert_refused(
        r#"{"bond_model":"beam","bending_threshold_rule":"per_node"}"#,
        "bending_threshold_rule",
        "surface_strain",
    );
    assert!(RunConfig::from_json(&rule(beam)).is_ok());
}

/// On a shell, the rule gives every bond eps_th l / h from its own draw and length (with a
/// spread of the thresholds), and the default rule one angle times the strength factor.
#[test]
fn the_bending_rules_set_each_bonds_threshold() {
    let base = RunConfig {
        nodes: 300,
        bond_model: BondModel::Beam,
        breaking_strain_spread: 0.2,
        ..RunConfig::default()
    };
    let mesh = Arc::new(Mesh::generate(300, 1.0, base.placement, 0.5, 1).unwrap());
    let per_bond = Model::new(
        mesh.clone(),
        &RunConfig {
            bending_threshold_rule: BendingRule::SurfaceStrain,
            ..base.clone()
        },
    );
    for b in 0..mesh.bonds.len() {
        let expected = per_bond.breaking_strain[b] * per_bond.rest_length[b] / base.thickness;
        assert_eq!(per_bond.bending_threshold[b], expected);
    }
    let fixed = Model::new(mesh, &base);
    for (theta, eps) in fixed.bending_threshold.iter().zip(&fixed.breaking_strain) {
        assert!((theta - 2.0 * eps).abs() <= 1e-15, "{theta} {eps}");
    }
}

/// A cantilever with a tip load P: the exact Timoshenko solution, deflection
/// P x^2 (3L - x) / (6 E I) + P x / (kappa G A) and section rotation P x (2L - x) / (2 E I),
/// put on the nodes, is in equilibrium at every inner node, and the beams pull the tip back
/// with P and no moment; both bending planes, and a tip torque's linear twist.
#[test]
fn a_cantilever_with_a_tip_load_matches_timoshenko_beam_theory() {
    let (n_el, len, w, h) = (10, 1.0, 0.05, 0.01);
    let (model, bonds, cfg) = chain(n_el, len, w, h);
    let (e, g) = (cfg.young, cfg.young / (2.0 * (1.0 + cfg.poisson_ratio)));
    let (area, kappa) = (w * h, 5.0 / 6.0);
    // (direction of the deflection, axis of the section's rotation, second moment of area)
    let cases = [
        (DVec3::Z, -DVec3::Y, w * h.powi(3) / 12.0),
        (DVec3::Y, DVec3::Z, h * w.powi(3) / 12.0),
    ];
    for (dir, axis, i_a) in cases {
        let p = 3.0 * e * i_a * 1e-6 / len.powi(3);
        let x0 = &model.mesh.positions;
        let defl =
            |s: f64| p * s * s * (3.0 * len - s) / (6.0 * e * i_a) + p * s / (kappa * g * area);
        // Nodes spaced along x so that every chord keeps its rest length: no axial force (a
        // stretch of order slope^2 would pull with E A slope^2, as much as P itself).
        let l = len / n_el as f64;
        let mut along = 0.0;
        let x: Vec<[f64; 3]> = x0
            .iter()
            .enumerate()
            .map(|(k, &p0)| {
                if k > 0 {
                    let rise = defl(p0[0]) - defl(x0[k - 1][0]);
                    along += (l * l - rise * rise).sqrt();
                }
                [along, p0[1], p0[2]]
            })
            .zip(x0)
            .map(|(pk, p0)| (DVec3::from_array(pk) + defl(p0[0]) * dir).to_array())
            .collect();
        let q: Vec<DQuat> = x0
            .iter()
            .map(|p0| {
                let s = p0[0];
                DQuat::from_axis_angle(axis, p * s * (2.0 * len - s) / (2.0 * e * i_a))
            })
            .collect();
        let f = loads(&model, &bonds, x, &q);
        let moment = p * len;
        // Along the chain, round-off of the coordinates (1e-16) stretches a bond by k l 1e-16.
        let round_off = 1e-14 * model.stiffness[0] * model.rest_length[0];
        for (k, (fk, tk)) in f.iter().enumerate().skip(1).take(n_el - 1) {
            let across = *fk - fk.x * DVec3::X;
            assert!(
                across.length() < 1e-5 * p,
                "{dir}: node {k} force {fk} of P = {p:e}"
            );
            assert!(
                fk.x.abs() < 1e-5 * p + round_off,
                "{dir}: node {k} force {fk}"
            );
            assert!(tk.length() < 1e-5 * moment, "{dir}: node {k} torque {tk}");
        }
        let (ft, tt) = f[n_el];
        assert!(
            (ft + p * dir).length() < 1e-5 * p + round_off,
            "{dir}: tip force {ft}, want {}",
            -p * dir
        );
        assert!(tt.length() < 1e-5 * moment, "{dir}: tip torque {tt}");
        // The beams hand the load and its moment L x P on to the clamp.
        let (f0, t0) = f[0];
        assert!(
            (f0 - p * dir).length() < 1e-5 * p + round_off,
            "{dir}: clamp force {f0}"
        );
        assert!(
            (t0.dot(axis) - moment).abs() < 1e-4 * moment,
            "{dir}: clamp moment {t0}"
        );
    }
    // Torsion: a tip torque T twists the chain linearly, phi(x) = T x / (G J).
    let j = sim_core::bond::beam::sections::torsion_constant(w, h);
    let t = g * j * 1e-4 / len;
    let q: Vec<DQuat> = model
        .mesh
        .positions
        .iter()
        .map(|p0| DQuat::from_axis_angle(DVec3::X, t * p0[0] / (g * j)))
        .collect();
    let f = loads(&model, &bonds, model.mesh.positions.clone(), &q);
    for (k, (_, tk)) in f.iter().enumerate().skip(1).take(n_el - 1) {
        assert!(tk.length() < 1e-5 * t, "twist: node {k} torque {tk}");
    }
    assert!(
        (f[n_el].1 + t * DVec3::X).length() < 1e-5 * t,
        "tip torque {}",
        f[n_el].1
    );
}

/// The first bending mode of a clamped chain of 40 beams swings with Euler-Bernoulli's
/// frequency 1.8751^2 sqrt(E I / (rho A L^4)) to within 1 %, and velocity Verlet keeps its
/// energy (translation, rotation and elastic) to 1e-4.
#[test]
fn a_plucked_cantilever_swings_at_its_first_mode_frequency() {
    let (n_el, len, w, h) = (40, 1.0, 0.05, 0.05);
    let (model, bonds, cfg) = chain(n_el, len, w, h);
    let i_a = w * h.powi(3) / 12.0;
    let omega = 1.8751f64.powi(2) * (cfg.young * i_a / (cfg.density * w * h * len.powi(4))).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    // Start from rest in the static shape of a tip load (mostly the first mode).
    let amp = 1e-4;
    let x0 = &model.mesh.positions;
    let x: Vec<[f64; 3]> = x0
        .iter()
        .map(|p| {
            let s = p[0] / len;
            [p[0], p[1], p[2] + amp * 0.5 * s * s * (3.0 - s)]
        })
        .collect();
    let n = x.len();
    let mut st = State::new(x, vec![[0.0; 3]; n], true);
    {
        let rot = st.rot.as_mut().unwrap();
        for (k, p) in x0.iter().enumerate() {
            let s = p[0] / len;
            let slope = amp * 1.5 * s * (2.0 - s) / len;
            rot.q[k] = DQuat::from_axis_angle(-DVec3::Y, slope);
            rot.m[k] = DMat3::from_quat(rot.q[k]);
        }
    }
    let dt = 0.3 * model.dt_stable;
    let load = AnyLoad::Impact(Impact::new(0.0));
    let mut outs = vec![ChunkOutput::default(); n.div_ceil(CHUNK)];
    let mut forces = BeamForces {
        bonds: &bonds,
        load: &load,
        mass: &model.mass,
        inv_mass: &model.inv_mass,
        sections: model.beams.as_ref().unwrap(),
        outs: &mut outs,
        damping: false,
        vector: true,
    };
    let mut verlet = VelocityVerlet::new(dt);
    verlet.start(&mut st, &mut forces);
    let steps = (4.5 * period / dt) as usize;
    let mut samples = Vec::new();
    let (mut e_first, mut worst) = (None, 0.0f64);
    for k in 0..steps {
        let diag = k % 50 == 0;
        verlet.step(&mut st, &mut forces, diag);
        if diag {
            let o = &forces.outs;
            let e: f64 = o.iter().map(|c| c.kinetic + c.rotational + c.elastic).sum();
            let e0 = *e_first.get_or_insert(e);
            worst = worst.max((e - e0).abs() / e0);
            samples.push((k as f64 * dt, st.x_at_forces[n - 1][2] - 1.0));
        }
    }
    let (measured, crossings) = oscillation_period(&samples).expect("an oscillation");
    assert!(crossings >= 8);
    assert!(
        (measured / period - 1.0).abs() < 0.01,
        "period {measured} against beam theory {period}"
    );
    assert!(worst < 1e-4, "energy drift {worst:e}");
}

fn beam_shell(nodes: usize, energy_ratio: f64) -> RunConfig {
    RunConfig {
        nodes,
        bond_model: BondModel::Beam,
        loading: Loading::impact(energy_ratio),
        ..RunConfig::default()
    }
}

/// Largest relative change of kinetic + rotational + elastic energy over `steps` steps.
fn energy_drift(cfg: &RunConfig, steps: usize) -> f64 {
    let mut sim = Simulation::new(cfg).unwrap();
    let (mut e0, mut worst) = (None, 0.0f64);
    for _ in 0..steps {
        sim.advance(true);
        let s = sim.last_scalars();
        let e = s.kinetic + s.rotational + s.elastic;
        let e0 = *e0.get_or_insert(e);
        worst = worst.max((e - e0).abs() / e0);
    }
    assert_eq!(sim.broken_log().len(), 0);
    worst
}

/// A beam shell under a weak impact keeps its energy to second order in dt (the co-rotational
/// frame's approximation leaves no drift that would spoil that), and the radial motion does
/// not bend anything: no rotational energy.
#[test]
fn a_beam_shell_conserves_energy_to_second_order() {
    // Small enough that the inward half of the breathing stays below the shell's buckling
    // strain (about h / R here).
    let mut cfg = beam_shell(1500, 0.01);
    cfg.dt_fraction = 0.2;
    let coarse = energy_drift(&cfg, 6000);
    cfg.dt_fraction = 0.1;
    let fine = energy_drift(&cfg, 12_000);
    assert!(coarse < 1e-4, "drift {coarse:e}");
    let ratio = coarse / fine;
    assert!(
        (3.0..5.5).contains(&ratio),
        "drift {coarse:e} -> {fine:e}, ratio {ratio}"
    );
}

/// Objectivity: turning a deformed state rigidly (positions and orientations) turns every
/// force and torque with it and changes no energy; a rigid turn of the rest state loads
/// nothing.
#[test]
fn a_rigid_rotation_turns_the_loads_and_strains_nothing() {
    let cfg = beam_shell(3000, 0.0);
    let mesh = Arc::new(
        Mesh::generate(
            cfg.nodes,
            cfg.radius,
            cfg.placement,
            cfg.min_separation,
            cfg.seed,
        )
        .unwrap(),
    );
    let model = Model::new(mesh.clone(), &cfg);
    let bonds = table(&model);
    let turn = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
    // A rest state turned rigidly: no force, no torque.
    let x_turned: Vec<[f64; 3]> = mesh
        .positions
        .iter()
        .map(|&p| (turn * DVec3::from_array(p)).to_array())
        .collect();
    let rest = loads(&model, &bonds, x_turned, &vec![turn; mesh.n_nodes()]);
    let scale = 1e-3 * model.stiffness[0] * model.rest_length[0];
    assert!(rest
        .iter()
        .all(|(f, t)| f.length() < 1e-9 * scale && t.length() < 1e-9 * scale));
    // A deformed state and its turned copy.
    let wobble = |k: usize, a: f64| (k as f64 * a).sin() * 1e-3;
    let x: Vec<[f64; 3]> = mesh
        .positions
        .iter()
        .enumerate()
        .map(|(k, &p)| {
            [
                p[0] + wobble(k, 1.3),
                p[1] + wobble(k, 2.1),
                p[2] + wobble(k, 0.7),
            ]
        })
        .collect();
    let q: Vec<DQuat> = (0..mesh.n_nodes())
        .map(|k| {
            DQuat::from_scaled_axis(
                DVec3::new(wobble(k, 0.3), wobble(k, 1.7), wobble(k, 2.9)) * 10.0,
            )
        })
        .collect();
    let a = loads(&model, &bonds, x.clone(), &q);
    let xt: Vec<[f64; 3]> = x
        .iter()
        .map(|&p| (turn * DVec3::from_array(p)).to_array())
        .collect();
    let qt: Vec<DQuat> = q.iter().map(|&qk| turn * qk).collect();
    let b = loads(&model, &bonds, xt, &qt);
    let big = a
        .iter()
        .map(|(f, t)| f.length().max(t.length()))
        .fold(0.0, f64::max);
    assert!(big > 1e3 * scale * 1e-9, "the deformation loads the bonds");
    for ((fa, ta), (fb, tb)) in a.iter().zip(&b) {
        assert!((turn * *fa - *fb).length() < 1e-9 * big);
        assert!((turn * *ta - *tb).length() < 1e-9 * big);
    }
}

/// Beams with breaking, disorder, dashpots, pressure and softening: bit-identical for 1 and 2
/// threads.
#[test]
fn beam_results_do_not_depend_on_the_thread_count() {
    for (loading, softening) in [(Loading::impact(1.1), 0.0), (Loading::pressure(0.7), 0.3)] {
        let cfg = RunConfig {
            nodes: 6000,
            max_time: 3.0,
            bond_model: BondModel::Beam,
            threshold_distribution: ThresholdDistribution::Weibull,
            damping: 0.1,
            rotational_damping: 0.1,
            softening,
            loading,
            ..RunConfig::default()
        };
        let run = |threads: usize| {
            on_threads(threads, || {
                let mut sim = Simulation::new(&cfg).unwrap();
                let mut s = sim.run(&mut [], &RunControl::default());
                s.wall_s = 0.0;
                s.counters = Default::default();
                s.threads = 0;
                (s, sim.positions().to_vec())
            })
        };
        let (s1, x1) = run(1);
        let (s2, x2) = run(2);
        assert!(s1.broken_bonds > 300, "{} broken", s1.broken_bonds);
        assert!(s1.energy.relative_residual < 1e-2, "{:?}", s1.energy);
        assert_eq!(s1, s2);
        assert!(x1
            .iter()
            .zip(&x2)
            .all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)));
    }
}

/// The AVX2 paths (four beams and four nodes at a time) and the one-at-a-time loops give the
/// same positions, energy ledger and broken bonds, bit for bit, with breaking, dashpots and
/// softening.
#[test]
fn vector_and_scalar_beam_paths_agree_bit_for_bit() {
    let cfg = RunConfig {
        nodes: 4000,
        max_time: 2.0,
        bond_model: BondModel::Beam,
        threshold_distribution: ThresholdDistribution::Weibull,
        damping: 0.1,
        rotational_damping: 0.1,
        softening: 0.3,
        loading: Loading::impact(0.9),
        ..RunConfig::default()
    };
    let run = |vector: bool| {
        let mut sim = Simulation::new(&cfg).unwrap();
        sim.set_vector_path(vector);
        let s = sim.run(&mut [], &RunControl::default());
        (
            (s.broken_bonds, s.energy),
            sim.positions().to_vec(),
            sim.broken_log().to_vec(),
        )
    };
    let (n1, x1, b1) = run(true);
    let (n2, x2, b2) = run(false);
    assert!(n1.0 > 100, "{} broken", n1.0);
    assert_eq!((n1, b1), (n2, b2));
    assert!(x1
        .iter()
        .zip(&x2)
        .all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)));
}
