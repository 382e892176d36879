//! Validation of the dynamics against analytic results and invariants.

mod common;

use common::on_threads;
use sim_core::config::{Integrator, Loading, RunConfig};
use sim_core::fragments::label_fragments;
use sim_core::geometry::Mesh;
use sim_core::observables::oscillation_period;
use sim_core::{RunControl, Simulation, StopReason};
use std::sync::Arc;

fn impact(nodes: usize, energy_ratio: f64) -> RunConfig {
    RunConfig {
        nodes,
        loading: Loading::impact(energy_ratio),
        ..RunConfig::default()
    }
}

fn pressure(nodes: usize, ratio: f64) -> RunConfig {
    RunConfig {
        nodes,
        loading: Loading::pressure(ratio),
        ..RunConfig::default()
    }
}

fn bond_strains(sim: &Simulation) -> Vec<f64> {
    let x = sim.positions();
    sim.mesh()
        .bonds
        .iter()
        .zip(&sim.model.rest_length)
        .map(|(&[i, j], &l0)| {
            let (a, b) = (x[i as usize], x[j as usize]);
            let l = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            l / l0 - 1.0
        })
        .collect()
}

#[test]
fn breathing_period_matches_theory() {
    let mut cfg = impact(5000, 1e-6);
    cfg.max_time = 30.0;
    cfg.quiet_time = 1e5;
    cfg.sample_interval = Some(0.02);
    let mut sim = Simulation::new(&cfg).unwrap();
    let s = sim.run(&mut [], &RunControl::default());
    assert_eq!(s.broken_bonds, 0);
    let r0 = cfg.radius;
    let samples: Vec<(f64, f64)> = sim
        .series()
        .iter()
        .map(|r| (r.t, r.scalars.mean_radius - r0))
        .collect();
    let (period, crossings) = oscillation_period(&samples).expect("an oscillation");
    assert!(crossings >= 8, "only {crossings} crossings");
    let theory = 2.0 * std::f64::consts::PI * r0 * (cfg.density / (2.0 * cfg.young)).sqrt();
    let err = (period - theory).abs() / theory;
    assert!(
        err < 0.01,
        "period {period} vs {theory}: {:.3} %",
        100.0 * err
    );
}

#[test]
fn static_pressure_gives_the_membrane_strain_uniformly() {
    let target = 1e-4;
    let mut cfg = pressure(3000, 0.0);
    let p = 2.0 * cfg.young * cfg.thickness * target / cfg.radius;
    cfg.loading = Loading::Pressure {
        pressure: Some(p),
        pressure_ratio: None,
        pressure_split: Default::default(),
        vent: false,
        leak_speed: 0.0,
        escape_fraction: None,
    };
    cfg.damping = 1.0;
    let mut sim = Simulation::new(&cfg).unwrap();
    let steps = (60.0 * cfg.natural_units().transit_time / sim.dt) as usize;
    for _ in 0..steps {
        sim.advance(false);
    }
    let eps = bond_strains(&sim);
    let mean = eps.iter().sum::<f64>() / eps.len() as f64;
    let sd = (eps.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / eps.len() as f64).sqrt();
    let theory = p * cfg.radius / (2.0 * cfg.young * cfg.thickness);
    assert!(
        (mean - theory).abs() / theory < 0.01,
        "mean strain {mean:e} vs {theory:e}"
    );
    assert!(sd / mean < 0.01, "strain sd/mean = {:.4}", sd / mean);
}

/// Largest |E(t) - E(0)| / E(0) with E = kinetic + elastic - work over `steps` steps.
fn max_energy_drift(cfg: &RunConfig, steps: usize) -> f64 {
    let mut sim = Simulation::new(cfg).unwrap();
    let mut worst = 0.0f64;
    let mut e0 = None;
    let mut scale = 0.0f64;
    for _ in 0..steps {
        sim.advance(true);
        let s = sim.last_scalars();
        let e = s.kinetic + s.elastic - s.work;
        scale = scale.max(s.kinetic + s.elastic).max(s.work.abs());
        assert_eq!(sim.broken_log().len(), 0);
        let e0 = *e0.get_or_insert(e);
        worst = worst.max((e - e0).abs());
    }
    worst / scale
}

#[test]
fn energy_is_conserved_to_second_order() {
    // Far below the threshold: a breathing amplitude of 1e-4 strain (impact) and a pressure
    // oscillating between 0 and 0.3 eps_c. (Under impact, the inward half of the breathing
    // compresses the membrane, which then buckles and crumples over tens of periods: a property
    // of a network without bending stiffness, so the impact amplitude is kept tiny.)
    let mut tiny_impact = impact(1500, 0.0);
    tiny_impact.loading = Loading::Impact {
        velocity: Some(1e-4 * (2.0f64).sqrt()),
        energy_ratio: None,
    };
    for base in [tiny_impact, pressure(1500, 0.15)] {
        let mut cfg = base;
        cfg.dt_fraction = 0.1;
        let coarse = max_energy_drift(&cfg, 20_000);
        cfg.dt_fraction = 0.05;
        let fine = max_energy_drift(&cfg, 20_000);
        assert!(coarse < 1e-4, "{:?}: drift {coarse:e}", cfg.loading);
        let ratio = coarse / fine;
        assert!(
            (3.0..5.5).contains(&ratio),
            "{:?}: drift {coarse:e} -> {fine:e}, ratio {ratio}",
            cfg.loading
        );
    }
}

#[test]
fn ledger_balances_with_breaking_and_damping() {
    for (mut cfg, what) in [
        (impact(5000, 1.0), "impact"),
        (pressure(5000, 1.3), "pressure"),
    ] {
        cfg.damping = 0.1;
        cfg.max_time = 10.0;
        for integrator in [Integrator::VelocityVerlet, Integrator::Gear] {
            cfg.integrator = integrator;
            let mut sim = Simulation::new(&cfg).unwrap();
            let s = sim.run(&mut [], &RunControl::default());
            assert!(
                s.broken_bonds > 100,
                "{what}, {integrator:?}: only {} bonds broke",
                s.broken_bonds
            );
            assert!(s.energy.dissipated > 0.0);
            assert!(
                s.energy.relative_residual < 1e-3,
                "{what}, {integrator:?}: residual {:e}",
                s.energy.relative_residual
            );
        }
    }
}

/// |sum m v| relative to a scale: sum m |v|, or the gross impulse of the pressure
/// P0 * 4 pi R^2 * t if that is larger (round-off accumulates with the forces applied).
fn momentum(sim: &Simulation) -> f64 {
    let (mut p, mut scale) = ([0.0f64; 3], 0.0f64);
    for (v, m) in sim.half_step_velocities().iter().zip(&sim.model.mass) {
        for k in 0..3 {
            p[k] += m * v[k];
        }
        scale += m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    }
    let r = sim.cfg.radius;
    let gross = sim.cfg.pressure() * 4.0 * std::f64::consts::PI * r * r * sim.time();
    (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() / scale.max(gross)
}

#[test]
fn momentum_stays_zero() {
    // Impact: through the whole break-up.
    let mut sim = Simulation::new(&impact(3000, 1.2)).unwrap();
    for _ in 0..3000 {
        sim.advance(false);
    }
    assert!(sim.broken_log().len() > 1000);
    assert!(
        momentum(&sim) < 1e-12,
        "impact: momentum {:e}",
        momentum(&sim)
    );
    // Pressure on the closed (cracked but not yet torn apart) surface: the forces cancel.
    let mut sim = Simulation::new(&pressure(3000, 1.5)).unwrap();
    let mut steps = 0;
    while sim.broken_log().len() < 20 {
        sim.advance(false);
        steps += 1;
        assert!(steps < 100_000);
    }
    assert!(
        momentum(&sim) < 1e-12,
        "pressure: momentum {:e}",
        momentum(&sim)
    );
}

#[test]
fn a_rigid_rotation_changes_nothing() {
    let cfg = pressure(2000, 1.4);
    let mesh = Mesh::generate(
        cfg.nodes,
        cfg.radius,
        cfg.placement,
        cfg.min_separation,
        cfg.seed,
    )
    .unwrap();
    // Rotation by 0.7 rad about the axis (1, 2, 3)/sqrt(14) (Rodrigues).
    let (ax, th) = (
        [
            1.0f64 / 14f64.sqrt(),
            2.0 / 14f64.sqrt(),
            3.0 / 14f64.sqrt(),
        ],
        0.7f64,
    );
    let rot = |p: [f64; 3]| {
        let (c, s) = (th.cos(), th.sin());
        let d = ax[0] * p[0] + ax[1] * p[1] + ax[2] * p[2];
        let cr = [
            ax[1] * p[2] - ax[2] * p[1],
            ax[2] * p[0] - ax[0] * p[2],
            ax[0] * p[1] - ax[1] * p[0],
        ];
        [0, 1, 2].map(|k| p[k] * c + cr[k] * s + ax[k] * d * (1.0 - c))
    };
    let rotated =
        Mesh::from_points(mesh.positions.iter().map(|&p| rot(p)).collect(), cfg.radius).unwrap();
    assert_eq!(rotated.bonds, mesh.bonds);
    let mut a = Simulation::with_mesh(Arc::new(mesh), &cfg).unwrap();
    let mut b = Simulation::with_mesh(Arc::new(rotated), &cfg).unwrap();
    for _ in 0..1500 {
        a.advance(false);
        b.advance(false);
    }
    let (ea, eb) = (bond_strains(&a), bond_strains(&b));
    let worst = ea
        .iter()
        .zip(&eb)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "strain differs by {worst:e}");
    // Rotating the state itself leaves every strain as it is.
    let before = bond_strains(&a);
    let n = a.positions().len();
    let x_rot: Vec<[f64; 3]> = a.positions().iter().map(|&p| rot(p)).collect();
    let l0 = &a.model.rest_length;
    for (k, &[i, j]) in a.mesh().bonds.iter().enumerate() {
        let (p, q) = (x_rot[i as usize], x_rot[j as usize]);
        let l = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        assert!((l / l0[k] - 1.0 - before[k]).abs() < 1e-12 * (1.0 + before[k].abs()));
    }
    assert_eq!(n, 2000);
}

fn comparable(mut s: sim_core::RunSummary) -> sim_core::RunSummary {
    s.wall_s = 0.0;
    s.counters = Default::default();
    s.threads = 0;
    s
}

#[test]
fn same_seed_same_result_and_thread_count_does_not_matter() {
    let cfg = impact(6000, 1.1);
    let run = |threads: usize| {
        on_threads(threads, || {
            let mut sim = Simulation::new(&cfg).unwrap();
            let s = sim.run(&mut [], &RunControl::default());
            (
                comparable(s),
                sim.positions().to_vec(),
                sim.broken_log().to_vec(),
            )
        })
    };
    let (s1, x1, b1) = run(1);
    let (s2, x2, b2) = run(2);
    let (s3, x3, _) = run(2);
    assert!(s1.broken_bonds > 1000);
    assert_eq!(s1, s2);
    assert_eq!(s2, s3);
    assert_eq!(b1, b2);
    // Bit-identical positions.
    assert!(x1
        .iter()
        .zip(&x2)
        .all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)));
    assert_eq!(x2, x3);
    let mut other = cfg.clone();
    other.seed = 2;
    let mut sim = Simulation::new(&other).unwrap();
    assert_ne!(
        comparable(sim.run(&mut [], &RunControl::default())).fragment_masses,
        s1.fragment_masses
    );
}

/// The same with every path of the kernel: pressure (torn and vented triangles), dashpots,
/// the Gear integrator, on three chunks of nodes (bonds and triangles between chunks).
#[test]
fn thread_count_does_not_matter_with_pressure_dashpots_venting_and_gear() {
    for (vent, integrator) in [
        (true, Integrator::VelocityVerlet),
        (false, Integrator::Gear),
    ] {
        let mut cfg = pressure(6000, 0.6);
        cfg.damping = 0.05;
        cfg.max_time = 4.0;
        cfg.integrator = integrator;
        if let Loading::Pressure { vent: v, .. } = &mut cfg.loading {
            *v = vent;
        }
        let run = |threads: usize| {
            on_threads(threads, || {
                let mut sim = Simulation::new(&cfg).unwrap();
                let s = sim.run(&mut [], &RunControl::default());
                (comparable(s), sim.positions().to_vec())
            })
        };
        let (s1, x1) = run(1);
        let (s2, x2) = run(2);
        assert!(
            s1.broken_bonds > 500,
            "vent {vent}: {} broken",
            s1.broken_bonds
        );
        assert_eq!(s1, s2, "vent {vent}, {integrator:?}");
        assert!(x1
            .iter()
            .zip(&x2)
            .all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)));
    }
}

fn leaking(mut cfg: RunConfig, speed: f64) -> RunConfig {
    if let Loading::Pressure { leak_speed, .. } = &mut cfg.loading {
        *leak_speed = speed;
    }
    cfg
}

/// The leak law on the load alone: P(t) = P0 exp(-u c A_open t / V0), A_open the initial area
/// of the triangles with a broken edge, each counted once.
#[test]
fn a_leaking_gas_loses_pressure_at_the_orifice_rate() {
    use sim_core::load::{enclosed_volume, Load, Pressure, TriangleTable};
    let mesh = Mesh::generate(2000, 1.0, Default::default(), 0.5, 3).unwrap();
    let volume = enclosed_volume(&mesh);
    let sphere = 4.0 / 3.0 * std::f64::consts::PI;
    assert!(
        volume < sphere && volume > 0.99 * sphere,
        "volume {volume} against {sphere}"
    );
    let table = TriangleTable::new(&mesh, Default::default(), &vec![0.02; mesh.bonds.len()]);
    let (p0, speed) = (3.0e5, 40.0);
    let mut load = Pressure::new(p0, table, false).leaking(speed, volume);
    let dt = 1e-3;
    for _ in 0..10 {
        load.elapse(dt);
    }
    assert_eq!(load.pressure, p0, "a closed shell keeps its gas");
    // The three edges of triangle 0 and one more bond: triangle 0 counts once.
    let t0 = mesh.triangles[0];
    let edge = |a: u32, b: u32| {
        mesh.bonds
            .iter()
            .position(|&[i, j]| (i, j) == (a.min(b), a.max(b)))
            .expect("an edge")
    };
    let broken = [
        edge(t0[0], t0[1]),
        edge(t0[1], t0[2]),
        edge(t0[2], t0[0]),
        100,
    ];
    let mut opened = std::collections::BTreeSet::new();
    for &b in &broken {
        load.bond_broken(b, &mesh);
        opened.extend(mesh.bond_triangles[b].iter().copied());
    }
    assert_eq!(opened.len(), 6);
    let area: f64 = opened
        .iter()
        .map(|&t| {
            let [a, b, c] = mesh.triangles[t as usize].map(|i| mesh.positions[i as usize]);
            let (u, w) = (
                glam::DVec3::from_array(b) - glam::DVec3::from_array(a),
                glam::DVec3::from_array(c) - glam::DVec3::from_array(a),
            );
            0.5 * u.cross(w).length()
        })
        .sum();
    assert!((load.open_area - area).abs() < 1e-12 * area);
    let steps = 500;
    for _ in 0..steps {
        load.elapse(dt);
    }
    let expected = p0 * (-speed * area / volume * steps as f64 * dt).exp();
    assert!(
        (load.pressure - expected).abs() < 1e-10 * expected,
        "{} against {expected}",
        load.pressure
    );
    assert!(load.pressure < 0.9 * p0, "the test must see a decay");
}

/// `leak_speed` outside 0 ..= 1000 is named with its range; a sealed gas (0) is left out when
/// a config is written, so configs and sweep records from before the field read the same.
#[test]
fn leak_speed_is_checked_and_left_out_when_zero() {
    for bad in ["-1", "2000", "-0.001"] {
        let text = format!(
            r#"{{"loading":{{"kind":"pressure","pressure_ratio":0.2,"leak_speed":{bad}}}}}"#
        );
        let e = RunConfig::from_json(&text).unwrap_err();
        assert_eq!(e.field, "loading.leak_speed", "{bad}: {e}");
        assert!(e.message.contains("[0, 1000]"), "{bad}: {e}");
    }
    let sealed = serde_json::to_string(&pressure(100, 0.2).loading).unwrap();
    assert!(!sealed.contains("leak_speed"), "{sealed}");
    let leaking = serde_json::to_value(&leaking(pressure(100, 0.2), 0.5).loading).unwrap();
    assert_eq!(leaking["leak_speed"], 0.5);
}

/// A whole run: a gas that leaks fast stops pushing once the shell tears, and the ledger still
/// closes; on a shell that does not tear the leak changes nothing, bit for bit.
#[test]
fn a_leaking_pressure_vessel_stops_being_pushed() {
    let run = |cfg: &RunConfig| {
        let mut sim = Simulation::new(cfg).unwrap();
        let s = sim.run(&mut [], &RunControl::default());
        let work = sim.last_scalars().work;
        let p = sim.pressure().unwrap();
        let ratio = p / cfg.natural_units().p_star;
        assert!((s.load.final_pressure_ratio - ratio).abs() <= 1e-12 * ratio.max(1e-300));
        (s, work, p, sim.positions().to_vec())
    };
    let mut cfg = pressure(3000, 0.6);
    cfg.max_time = 6.0;
    let (sealed, sealed_work, p_sealed, _) = run(&cfg);
    let (leak, leak_work, p_leak, _) = run(&leaking(cfg.clone(), 1000.0));
    let p0 = cfg.pressure();
    assert_eq!(p_sealed, p0);
    assert!(p_leak < 1e-6 * p0, "pressure left {p_leak} of {p0}");
    assert!(
        leak_work < 0.5 * sealed_work,
        "work {leak_work} leaking against {sealed_work} sealed"
    );
    assert!(leak.broken_bonds > 0 && leak.broken_bonds < sealed.broken_bonds);
    assert!(
        leak.energy.relative_residual < 1e-3,
        "residual {:e}",
        leak.energy.relative_residual
    );
    let mut gentle = pressure(2000, 0.05);
    gentle.max_time = 2.0;
    let (s0, _, p_gentle, x0) = run(&gentle);
    let (s1, _, p_gentle_leak, x1) = run(&leaking(gentle.clone(), 1000.0));
    assert_eq!(s0.broken_bonds, 0);
    assert_eq!(p_gentle, p_gentle_leak);
    assert!(x0
        .iter()
        .zip(&x1)
        .all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)));
    assert_eq!(s1.broken_bonds, 0);
}

#[test]
fn fragment_labels_equal_a_breadth_first_search() {
    use rand::{Rng, SeedableRng};
    let mesh = Mesh::generate(4000, 1.0, Default::default(), 0.5, 4).unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    for p_keep in [0.9, 0.6, 0.45, 0.2] {
        let intact: Vec<bool> = (0..mesh.bonds.len())
            .map(|_| rng.random::<f64>() < p_keep)
            .collect();
        let labels = label_fragments(mesh.n_nodes(), &mesh.bonds, &intact);
        // BFS labelling: visit nodes in index order, so each component's first node is its minimum.
        let n = mesh.n_nodes();
        let mut adj = vec![Vec::new(); n];
        for (b, &[i, j]) in mesh.bonds.iter().enumerate() {
            if intact[b] {
                adj[i as usize].push(j as usize);
                adj[j as usize].push(i as usize);
            }
        }
        let mut bfs = vec![u32::MAX; n];
        for s in 0..n {
            if bfs[s] != u32::MAX {
                continue;
            }
            bfs[s] = s as u32;
            let mut queue = std::collections::VecDeque::from([s]);
            while let Some(u) = queue.pop_front() {
                for &w in &adj[u] {
                    if bfs[w] == u32::MAX {
                        bfs[w] = s as u32;
                        queue.push_back(w);
                    }
                }
            }
        }
        assert_eq!(labels, bfs, "p_keep = {p_keep}");
    }
}

#[test]
fn strong_impact_shatters_and_weak_impact_does_not() {
    let mut strong = impact(5000, 100.0); // v0 = 10 v*
    strong.max_time = 10.0;
    let s = Simulation::new(&strong)
        .unwrap()
        .run(&mut [], &RunControl::default());
    assert!(
        s.m_max_over_m_tot < 0.2,
        "M_max/M_tot = {}",
        s.m_max_over_m_tot
    );
    let weak = impact(5000, 0.09); // v0 = 0.3 v*
    let s = Simulation::new(&weak)
        .unwrap()
        .run(&mut [], &RunControl::default());
    assert_eq!(s.n_fragments, 1);
    assert_eq!(s.broken_bonds, 0);
    assert_eq!(s.stop_reason, StopReason::Relaxed);
}

/// The AVX2 paths (four springs and four nodes at a time) and the one-at-a-time loops give the
/// same positions, velocities, energy ledger and broken bonds, bit for bit.
#[test]
fn vector_and_scalar_force_paths_agree_bit_for_bit() {
    let damped = RunConfig {
        damping: 0.1,
        ..impact(4003, 1.1)
    };
    for cfg in [impact(4003, 1.1), pressure(4003, 0.6), damped] {
        let run = |vector: bool| {
            let mut sim = Simulation::new(&cfg).unwrap();
            sim.set_vector_path(vector);
            // Every 10th step a diagnostic one (the node pass's energy sums).
            for k in 0..1500 {
                sim.advance(k % 10 == 0);
            }
            let ledger = [sim.imparted_energy(), sim.residual()].map(f64::to_bits);
            let v = sim.half_step_velocities().to_vec();
            (
                sim.positions().to_vec(),
                (sim.broken_log().to_vec(), v, ledger),
            )
        };
        let (xa, ba) = run(true);
        let (xb, bb) = run(false);
        assert!(
            ba.0.len() > 100,
            "{:?}: only {} bonds broke",
            cfg.loading,
            ba.0.len()
        );
        assert!(
            ba == bb,
            "{:?}: the broken-bond logs, velocities or ledgers differ",
            cfg.loading
        );
        assert!(xa
            .iter()
            .zip(&xb)
            .all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)));
    }
}

#[test]
fn skipped_work_changes_the_cost_not_the_result() {
    use sim_core::Skips;
    let mut cfg = impact(3000, 1.2);
    cfg.max_time = 3.0;
    /// Wants a frame with fragment ids every 5th step, like a viewer; keeps them all.
    struct Viewer(Vec<Vec<u32>>);
    impl sim_core::Sink for Viewer {
        fn need(&mut self, step: u64, _time: f64) -> sim_core::FrameNeed {
            sim_core::FrameNeed {
                frame: step.is_multiple_of(5),
                fragment_ids: true,
            }
        }
        fn frame(&mut self, f: &sim_core::Frame) {
            self.0.push(f.fragment_ids.expect("ids asked for").to_vec());
        }
        fn finish(&mut self, _last: &sim_core::Frame, _s: &sim_core::RunSummary) {}
    }
    let run = |skips: Skips| {
        let mut sim = Simulation::new(&cfg).unwrap();
        sim.set_skips(skips);
        let mut viewer = Viewer(Vec::new());
        let s = sim.run(&mut [&mut viewer], &RunControl::default());
        (comparable(s), sim.counters.labellings, viewer.0)
    };
    let (on, labellings_on, frames_on) = run(Skips::default());
    assert!(on.broken_bonds > 1000);
    // Relabelling at every diagnostic step gives the same run, with more labellings.
    let (always, labellings_always, frames_always) = run(Skips {
        relabel_only_after_breaks: false,
        ..Skips::default()
    });
    assert_eq!(
        comparable(always.clone()).fragment_masses,
        on.fragment_masses
    );
    assert_eq!(always.broken_bonds, on.broken_bonds);
    assert!(labellings_always > labellings_on);
    assert!(frames_on.len() > 100 && frames_on == frames_always);
    // Broken bonds kept as force-free entries: the force sums run in another order, so the
    // trajectories part by round-off only; over 3 R/c the break-up is the same to 1 %.
    let (kept, _, _) = run(Skips {
        drop_broken_bonds: false,
        ..Skips::default()
    });
    let rel = (kept.broken_bonds as f64 - on.broken_bonds as f64).abs() / on.broken_bonds as f64;
    assert!(
        rel < 0.01,
        "{} against {}",
        kept.broken_bonds,
        on.broken_bonds
    );
    assert!(kept.energy.relative_residual < 1e-3);
}
