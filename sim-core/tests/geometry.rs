//! Tessellation invariants: closed 2-manifold, Delaunay, Voronoi areas and dual lengths.

use glam::DVec3;
use sim_core::geometry::voronoi::unit;
use sim_core::geometry::{Mesh, Placement};
use std::collections::HashMap;
use std::f64::consts::PI;

fn check_manifold(mesh: &Mesh) {
    let n = mesh.n_nodes();
    let (v, e, f) = (
        n as i64,
        mesh.bonds.len() as i64,
        mesh.triangles.len() as i64,
    );
    assert_eq!(v - e + f, 2, "Euler characteristic");
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for t in &mesh.triangles {
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "degenerate triangle {t:?}"
        );
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &c) in &directed {
        assert_eq!(c, 1, "directed edge {a}->{b} used {c} times");
        assert_eq!(
            directed.get(&(b, a)),
            Some(&1),
            "edge {a}->{b} has no opposite twin"
        );
    }
    let mut sorted = mesh.bonds.clone();
    sorted.dedup();
    assert_eq!(sorted.len(), mesh.bonds.len(), "duplicate bonds");
    assert_eq!(directed.len(), 2 * mesh.bonds.len());
}

/// Every triangle is a hull facet seen from outside: all other points lie on the inner side of
/// its plane (= empty circumcircle on the sphere), and it faces away from the centroid.
fn check_delaunay(mesh: &Mesh, tol: f64) {
    let p: Vec<DVec3> = mesh
        .positions
        .iter()
        .map(|&x| DVec3::from_array(x))
        .collect();
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| p[i as usize]);
        let nrm = unit((b - a).cross(c - a));
        assert!(nrm.dot(a) > 0.0, "triangle {t:?} faces inward");
        let off = nrm.dot(a);
        for (i, q) in p.iter().enumerate() {
            if t.contains(&(i as u32)) {
                continue;
            }
            assert!(
                nrm.dot(*q) <= off + tol,
                "point {i} inside the circumcircle of {t:?}"
            );
        }
    }
}

#[test]
fn tessellation_is_a_closed_delaunay_manifold_at_2000() {
    for placement in [Placement::PoissonDisk, Placement::Uniform] {
        let mesh = Mesh::generate(2000, 1.5, placement, 0.5, 11).unwrap();
        check_manifold(&mesh);
        check_delaunay(&mesh, 1e-12);
        assert_eq!(mesh.triangles.len(), 2 * 2000 - 4);
    }
}

#[test]
fn voronoi_areas_sum_to_the_sphere() {
    // Tiny N includes point sets that lie in one hemisphere (a triangle larger than a
    // hemisphere); every seed must still give positive cells summing to the sphere.
    let mut cases: Vec<(usize, f64, u64)> = (0..40)
        .flat_map(|seed| [(4, 1.0, seed), (5, 1.0, seed), (7, 1.0, seed)])
        .collect();
    cases.extend([(50, 2.0, 5), (5000, 0.7, 5), (100_000, 1.0, 5)]);
    for (n, r, seed) in cases {
        let mesh = Mesh::generate(n, r, Placement::PoissonDisk, 0.5, seed).unwrap();
        let total: f64 = mesh.cell_areas.iter().sum();
        let exact = 4.0 * PI * r * r;
        assert!(
            ((total - exact) / exact).abs() < 1e-12,
            "N={n}: {total} vs {exact}"
        );
        assert!(mesh.cell_areas.iter().all(|&a| a > 0.0));
    }
}

#[test]
fn dual_lengths_match_a_brute_force_voronoi_diagram() {
    // Independent construction: the Voronoi edge of bond ij is the arc of the bisecting great
    // circle of i and j on which i (and j) are nearer than every other point. Clip the full
    // circle against every other point's half-space and measure what is left.
    let n = 300;
    let mesh = Mesh::generate(n, 1.0, Placement::Uniform, 0.0, 3).unwrap();
    let p: Vec<DVec3> = mesh
        .positions
        .iter()
        .map(|&x| unit(DVec3::from_array(x)))
        .collect();
    let mut total_brute = 0.0;
    for (b, &[i, j]) in mesh.bonds.iter().enumerate() {
        let (pi, pj) = (p[i as usize], p[j as usize]);
        let nrm = unit(pi - pj);
        let u = unit(pi + pj);
        let w = nrm.cross(u);
        // Points on the circle: c(theta) = cos(theta) u + sin(theta) w, theta in (-pi, pi].
        let (mut lo, mut hi) = (-PI, PI);
        for (k, &pk) in p.iter().enumerate() {
            if k == i as usize || k == j as usize {
                continue;
            }
            // Need c . (pi - pk) >= 0: A cos + B sin >= 0, a half circle centred at atan2(B, A).
            let d = pi - pk;
            let (a, bb) = (u.dot(d), w.dot(d));
            let centre = bb.atan2(a);
            // Allowed: |theta - centre| <= pi/2 (mod 2 pi). theta = 0 (the midpoint of ij) is
            // inside for a Delaunay edge, so keep the interval around 0.
            let mut c = centre;
            while c > PI {
                c -= 2.0 * PI;
            }
            while c < -PI {
                c += 2.0 * PI;
            }
            lo = lo.max(c - PI / 2.0);
            hi = hi.min(c + PI / 2.0);
        }
        let brute = (hi - lo).max(0.0);
        total_brute += brute;
        assert!(
            (brute - mesh.dual_lengths[b]).abs() < 1e-9,
            "bond {b}: brute {brute} vs {}",
            mesh.dual_lengths[b]
        );
    }
    let total: f64 = mesh.dual_lengths.iter().sum();
    assert!(((total - total_brute) / total).abs() < 1e-10);
}

#[test]
fn near_degenerate_inputs_triangulate_cleanly() {
    // Platonic solids and a latitude-longitude grid: many exactly co-circular point sets.
    let s = 1.0 / 3f64.sqrt();
    let mut sets: Vec<Vec<[f64; 3]>> = vec![
        vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ],
        (0..8)
            .map(|k| {
                [
                    if k & 1 == 0 { s } else { -s },
                    if k & 2 == 0 { s } else { -s },
                    if k & 4 == 0 { s } else { -s },
                ]
            })
            .collect(),
    ];
    let mut grid = vec![[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
    for a in 1..12 {
        let th = PI * a as f64 / 12.0;
        for b in 0..24 {
            let ph = 2.0 * PI * b as f64 / 24.0;
            grid.push([th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]);
        }
    }
    sets.push(grid);
    // Tetrahedron and a tiny uniform set (all points possibly in one hemisphere).
    sets.push(vec![[s, s, s], [s, -s, -s], [-s, s, -s], [-s, -s, s]]);
    for set in sets {
        let n = set.len();
        let mesh = Mesh::from_points(set, 1.0).unwrap();
        check_manifold(&mesh);
        check_delaunay(&mesh, 1e-9);
        let total: f64 = mesh.cell_areas.iter().sum();
        assert!((total - 4.0 * PI).abs() < 1e-10, "N={n}: area {total}");
    }
    for n in [4, 5, 6, 12, 50] {
        for seed in 0..20 {
            let mesh = Mesh::generate(n, 1.0, Placement::Uniform, 0.0, seed).unwrap();
            check_manifold(&mesh);
        }
    }
}

#[test]
fn large_mesh_is_a_manifold() {
    let mesh = Mesh::generate(200_000, 1.0, Placement::Uniform, 0.0, 9).unwrap();
    check_manifold(&mesh);
}
