//! The networks' wave speeds: the pulses' time of flight against the triangular spring
//! lattice's analytic speeds, against the long-wave limit (the breathing mode), and the
//! measured table against a fresh measurement on another mesh.

use sim_core::config::{BondModel, CrossSection, RunConfig};
use sim_core::geometry::Mesh;
use sim_core::wave_measure::{breathing_period, measure, network, pulse_speed, Wave};
use sim_core::wave_speeds::{measured, rayleigh_ratio};
use std::collections::HashMap;
use std::sync::Arc;

/// The geodesic sphere of frequency f: every face of the icosahedron cut into f^2 triangles,
/// projected onto the unit sphere (10 f^2 + 2 nodes, a nearly regular triangular lattice).
fn geodesic(f: usize) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let v = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let faces = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut seen = HashMap::new();
    let mut points = Vec::new();
    for [a, b, c] in faces {
        for i in 0..=f {
            for j in 0..=f - i {
                let (wa, wb) = (i as f64 / f as f64, j as f64 / f as f64);
                let wc = 1.0 - wa - wb;
                let p: [f64; 3] = [0, 1, 2].map(|k| wa * v[a][k] + wb * v[b][k] + wc * v[c][k]);
                let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                let p = p.map(|x| x / r);
                let key = p.map(|x| (x * 1e9).round() as i64);
                seen.entry(key).or_insert_with(|| {
                    points.push(p);
                });
            }
        }
    }
    assert_eq!(points.len(), 10 * f * f + 2);
    Mesh::from_points(points, 1.0).unwrap()
}

/// Central springs of the dual-edge width on a triangular lattice have lambda = mu = sqrt(3)
/// k / 4 per unit area (k = E h w / l, w = l / sqrt(3): lambda = mu = E h / 4), so c_L =
/// sqrt(3) / 2 c, c_S = c / 2 and nu = 1/3; the geodesic sphere's lattice is nearly regular, and
/// its pulses' times of flight give these to 2 %.
#[test]
fn pulses_on_a_triangular_spring_lattice_run_at_its_analytic_speeds() {
    let cfg = RunConfig {
        bond_model: BondModel::Spring,
        cross_section: CrossSection::DualEdge,
        thickness: 0.01,
        ..RunConfig::default()
    };
    let (_, cfg) = network(&cfg).unwrap();
    let mesh = Arc::new(geodesic(30));
    let c_l = pulse_speed(&mesh, &cfg, Wave::Longitudinal, 1.0).unwrap();
    let c_s = pulse_speed(&mesh, &cfg, Wave::Shear, c_l).unwrap();
    assert!((c_l / (0.75f64.sqrt()) - 1.0).abs() < 0.02, "c_L = {c_l}");
    assert!((c_s / 0.5 - 1.0).abs() < 0.02, "c_S = {c_s}, c_L = {c_l}");
    let nu = (c_l * c_l - 2.0 * c_s * c_s) / (c_l * c_l);
    assert!((nu - 1.0 / 3.0).abs() < 0.03, "nu = {nu}");
    // The long-wave limit: the breathing mode's lambda + mu = E h / 2 as well.
    let t = breathing_period(&mesh, &cfg).unwrap();
    let sum = (std::f64::consts::PI / t).powi(2);
    assert!((sum / 0.5 - 1.0).abs() < 0.01, "lambda + mu = {sum}");
    assert!((rayleigh_ratio(c_s / c_l) - 0.9194).abs() < 0.01);
}

/// The random networks: the pulses' lambda + mu agrees with the breathing mode's (the long
/// waves) to 3 %, and a fresh measurement on another mesh (seed 2, N = 6000) with the table's
/// speeds to 3 %.
#[test]
fn the_measured_table_holds_on_another_mesh_and_in_the_long_wave_limit() {
    let paper: RunConfig =
        serde_json::from_str(include_str!("../../configs/paper-impact.json")).unwrap();
    let springs: RunConfig =
        serde_json::from_str(include_str!("../../configs/springs.json")).unwrap();
    for cfg in [paper, springs] {
        let table = measured(&cfg).expect("a measured model");
        let fresh = RunConfig {
            nodes: 6000,
            seed: 2,
            ..cfg.clone()
        };
        let m = measure(&fresh).unwrap();
        let ratio = m.breathing_lambda_plus_mu / (m.lambda + m.mu);
        assert!((ratio - 1.0).abs() < 0.03, "{:?}: {m:?}", cfg.bond_model);
        for (a, b) in [
            (m.speeds.longitudinal, table.longitudinal),
            (m.speeds.shear, table.shear),
            (m.speeds.rayleigh, table.rayleigh),
        ] {
            assert!(
                (a / b - 1.0).abs() < 0.03,
                "{:?}: {m:?} against {table:?}",
                cfg.bond_model
            );
        }
    }
}
