//! Tests of the chunked spring kernel ([`super::kernel`]): forces and energy against plain sums.
// Test set-ups are long by nature; the 100-line limit is for the library's functions.
#![allow(clippy::too_many_lines)]

use super::kernel::run;
use super::*;
use crate::dynamics::{NodeUpdate, CHUNK};
use crate::geometry::{Mesh, Placement};
use crate::load::{Pressure, TriangleTable};
use rand::{Rng, SeedableRng};

/// The chunked kernel against plain sums over all bonds and triangles: spring, dashpot and
/// pressure forces on every node and the elastic energy, on a strained, moving mesh of
/// three chunks.
#[test]
fn forces_and_energy_match_a_sum_over_all_bonds() {
    let mesh = Mesh::generate(2 * CHUNK + 900, 1.0, Placement::PoissonDisk, 0.5, 3).unwrap();
    let n = mesh.n_nodes();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
    let nb = mesh.bonds.len();
    let rest: Vec<f64> = mesh.rest_lengths();
    let stiffness: Vec<f64> = (0..nb).map(|_| rng.random_range(0.5..2.0)).collect();
    let damping: Vec<f64> = (0..nb).map(|_| rng.random_range(0.0..0.3)).collect();
    let breaking = vec![0.05; nb];
    let bonds = BondTable::new(
        n,
        CHUNK,
        &BondData {
            bonds: &mesh.bonds,
            stiffness: &stiffness,
            rest_length: &rest,
            breaking_strain: &breaking,
            damping: &damping,
            softening: 0.0,
        },
        |_| (),
    );
    let x: Vec<V3> = mesh
        .positions
        .iter()
        .map(|p| p.map(|c| c * (1.0 + rng.random_range(-1e-4..1e-4))))
        .collect();
    let v: Vec<V3> = (0..n)
        .map(|_| [0, 1, 2].map(|_| rng.random_range(-1.0..1.0)))
        .collect();
    let mass = vec![1.0; n];
    let triangles = TriangleTable::new(&mesh, Default::default(), &breaking);
    // Both paths, with and without dashpots (the AVX2 path where the CPU has it).
    for (damped, vector, pressure) in [
        (true, true, 0.0),
        (true, false, 0.0),
        (false, true, 0.0),
        (false, false, 0.02),
        (true, true, 0.02),
    ] {
        let load = Pressure::new(pressure, triangles.clone(), false);
        let inp = KernelInputs {
            bonds: &bonds,
            vector,
            damping: damped,
            load: &load,
            mass: &mass,
            inv_mass: &mass,
            x: &x,
            v: &v,
        };
        let (mut xo, mut vo) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
        let mut outs = vec![ChunkOutput::default(); n.div_ceil(CHUNK)];
        let e = Evaluation {
            update: NodeUpdate::Acceleration,
            half: 0.0,
            dt: 0.0,
            diagnostics: true,
        };
        run(&inp, &mut xo, &mut vo, &mut outs, e);
        let mut want = vec![[0.0f64; 3]; n];
        let mut elastic = 0.0;
        for (b, &[i, j]) in mesh.bonds.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            let d: V3 = [0, 1, 2].map(|c| x[j][c] - x[i][c]);
            let dv: V3 = [0, 1, 2].map(|c| v[j][c] - v[i][c]);
            let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let dot = dv[0] * d[0] + dv[1] * d[1] + dv[2] * d[2];
            let c = if damped { damping[b] } else { 0.0 };
            let fs = stiffness[b] * (1.0 - rest[b] / r) + c * dot / (r * r);
            for c in 0..3 {
                want[i][c] += fs * d[c];
                want[j][c] -= fs * d[c];
            }
            elastic += 0.5 * stiffness[b] * (r - rest[b]).powi(2);
        }
        // Pressure: P s_ti a_t on each corner, a_t = (x_b - x_a) x (x_c - x_a) / 2.
        for (t, corners) in mesh.triangles.iter().enumerate() {
            let [a, b, c] = corners.map(|v| x[v as usize]);
            let (u, w): (V3, V3) = (
                [0, 1, 2].map(|k| b[k] - a[k]),
                [0, 1, 2].map(|k| c[k] - a[k]),
            );
            let area = [
                0.5 * (u[1] * w[2] - u[2] * w[1]),
                0.5 * (u[2] * w[0] - u[0] * w[2]),
                0.5 * (u[0] * w[1] - u[1] * w[0]),
            ];
            for (k, &v) in corners.iter().enumerate() {
                for q in 0..3 {
                    want[v as usize][q] += pressure * mesh.fractions[t][k] * area[q];
                }
            }
        }
        let scale = want.iter().flatten().fold(0.0f64, |m, f| m.max(f.abs()));
        let worst = vo
            .iter()
            .zip(&want)
            .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
            .fold(0.0f64, f64::max);
        assert!(
            worst < 1e-12 * scale,
            "damped {damped}, vector {vector}, P {pressure}: force error {worst:e} of {scale:e}"
        );
        let got: f64 = outs.iter().map(|o| o.elastic).sum();
        assert!(
            (got - elastic).abs() < 1e-10 * elastic,
            "damped {damped}, vector {vector}, P {pressure}: elastic {got} against {elastic}"
        );
        assert!(outs.iter().all(|o| o.broken.is_empty()));
    }
}
