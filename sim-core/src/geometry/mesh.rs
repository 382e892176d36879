//! The tessellated sphere: nodes, triangles, bonds and the dual Voronoi quantities.

use super::placement::{place_points, Placement, PlacementError};
use super::sfc::sort_along_curve;
use super::triangulation::{triangulate_sphere, TriangulationError};
use super::voronoi::{arc, circumcentre, circumcentric_fractions, solid_angle, unit, V3};
use glam::DVec3;

/// A closed triangulated sphere with its Voronoi dual. Nodes are numbered along a Hilbert curve.
#[derive(Clone, Debug)]
pub struct Mesh {
    pub radius: f64,
    /// Node positions on the sphere.
    pub positions: Vec<V3>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Bonds (edges) as (low, high) node pairs, sorted.
    pub bonds: Vec<[u32; 2]>,
    /// For each bond, the triangle on the left of low -> high and the one on the left of high -> low.
    pub bond_triangles: Vec<[u32; 2]>,
    /// Spherical Voronoi cell area of each node; they sum to 4 pi R^2.
    pub cell_areas: Vec<f64>,
    /// Length (arc on the sphere) of the Voronoi edge dual to each bond.
    pub dual_lengths: Vec<f64>,
    /// Spherical circumcentre of each triangle (a Voronoi vertex), on the sphere of radius R.
    pub circumcentres: Vec<V3>,
    /// Circumcentric (Voronoi) fractions of each flat triangle's area, per corner; sum to 1.
    pub fractions: Vec<[f64; 3]>,
}

/// Why a mesh could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshError {
    Placement(PlacementError),
    Triangulation(TriangulationError),
}

impl std::fmt::Display for MeshError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MeshError::Placement(e) => e.fmt(f),
            MeshError::Triangulation(e) => e.fmt(f),
        }
    }
}
impl std::error::Error for MeshError {}

impl Mesh {
    /// Places `n` points by `placement` and tessellates the sphere of radius `radius`.
    pub fn generate(
        n: usize,
        radius: f64,
        placement: Placement,
        min_separation: f64,
        seed: u64,
    ) -> Result<Mesh, MeshError> {
        let mut points = place_points(n, radius, placement, min_separation, seed)
            .map_err(MeshError::Placement)?;
        sort_along_curve(&mut points, radius);
        Mesh::from_points(points, radius)
    }

    /// Tessellates given points (all at distance `radius` from the origin), keeping their order.
    pub fn from_points(positions: Vec<V3>, radius: f64) -> Result<Mesh, MeshError> {
        let triangles = triangulate_sphere(&positions).map_err(MeshError::Triangulation)?;
        let n = positions.len();
        let (bonds, bond_triangles) =
            bonds_with_triangles(n, &triangles).map_err(MeshError::Triangulation)?;
        let units: Vec<DVec3> = positions
            .iter()
            .map(|&p| unit(DVec3::from_array(p)))
            .collect();
        let r2 = radius * radius;
        let mut cell_areas = vec![0.0; n];
        let mut circumcentres = Vec::with_capacity(triangles.len());
        let mut fractions = Vec::with_capacity(triangles.len());
        let mut unit_cc = Vec::with_capacity(triangles.len());
        for t in &triangles {
            let [a, b, c] = t.map(|i| units[i as usize]);
            let cc = circumcentre(a, b, c);
            unit_cc.push(cc);
            circumcentres.push((cc * radius).to_array());
            let [pa, pb, pc] = t.map(|i| DVec3::from_array(positions[i as usize]));
            fractions.push(circumcentric_fractions(pa, pb, pc));
        }
        // Voronoi cell areas as fans: bond ij with triangles t1 (left of i -> j) and t2 adds
        // the triangle (i, C_t2, C_t1) to cell i and (j, C_t1, C_t2) to cell j. These kites
        // tile the sphere exactly, and each piece lies inside its (convex) cell, so it is
        // smaller than a hemisphere and the solid-angle formula holds even for tiny N, where a
        // Delaunay triangle itself may be larger than a hemisphere.
        for (&[i, j], &[t1, t2]) in bonds.iter().zip(&bond_triangles) {
            let (c1, c2) = (unit_cc[t1 as usize], unit_cc[t2 as usize]);
            cell_areas[i as usize] += solid_angle(units[i as usize], c2, c1) * r2;
            cell_areas[j as usize] += solid_angle(units[j as usize], c1, c2) * r2;
        }
        let dual_lengths = bond_triangles
            .iter()
            .map(|&[t1, t2]| radius * arc(unit_cc[t1 as usize], unit_cc[t2 as usize]))
            .collect();
        Ok(Mesh {
            radius,
            positions,
            triangles,
            bonds,
            bond_triangles,
            cell_areas,
            dual_lengths,
            circumcentres,
            fractions,
        })
    }

    pub fn n_nodes(&self) -> usize {
        self.positions.len()
    }

    /// Rest length of each bond (the initial chord length).
    pub fn rest_lengths(&self) -> Vec<f64> {
        self.bonds
            .iter()
            .map(|&[i, j]| {
                let (a, b) = (self.positions[i as usize], self.positions[j as usize]);
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
            })
            .collect()
    }

    /// The mean rest length of the bonds (the lattice's length scale).
    pub fn mean_bond_length(&self) -> f64 {
        self.rest_lengths().iter().sum::<f64>() / self.bonds.len().max(1) as f64
    }

    /// Rest area of each triangle.
    pub fn triangle_areas(&self) -> Vec<f64> {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| DVec3::from_array(self.positions[i as usize]));
                0.5 * (b - a).cross(c - a).length()
            })
            .collect()
    }
}

/// Bonds (low, high) and, per bond, its two triangles.
type BondsAndTriangles = (Vec<[u32; 2]>, Vec<[u32; 2]>);

/// Unique bonds (low, high) sorted, and the two triangles of each bond. Fails if the
/// triangulation is not a closed 2-manifold (an edge not in exactly two triangles with opposite
/// orientation).
fn bonds_with_triangles(
    n: usize,
    triangles: &[[u32; 3]],
) -> Result<BondsAndTriangles, TriangulationError> {
    // Directed edges a -> b bucketed by a (CSR), each with the triangle on its left.
    let mut start = vec![0u32; n + 1];
    for t in triangles {
        for &a in t {
            start[a as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut out: Vec<(u32, u32)> = vec![(0, 0); triangles.len() * 3];
    for (ti, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            out[fill[a as usize] as usize] = (b, ti as u32);
            fill[a as usize] += 1;
        }
    }
    let mut bonds = Vec::with_capacity(triangles.len() * 3 / 2);
    let mut bond_triangles = Vec::with_capacity(triangles.len() * 3 / 2);
    for a in 0..n {
        let seg = &mut out[start[a] as usize..start[a + 1] as usize];
        seg.sort_unstable();
        for w in seg.windows(2) {
            if w[0].0 == w[1].0 {
                return Err(TriangulationError::Degenerate(format!(
                    "directed edge {a} -> {} twice",
                    w[0].0
                )));
            }
        }
    }
    for a in 0..n {
        for idx in start[a] as usize..start[a + 1] as usize {
            let (b, t_ab) = out[idx];
            if (a as u32) < b {
                let seg = &out[start[b as usize] as usize..start[b as usize + 1] as usize];
                let rev = seg
                    .binary_search_by_key(&(a as u32), |e| e.0)
                    .map_err(|_| {
                        TriangulationError::Degenerate(format!("edge {a} -> {b} has no twin"))
                    })?;
                bonds.push([a as u32, b]);
                bond_triangles.push([t_ab, seg[rev].1]);
            }
        }
    }
    if bonds.len() * 2 != triangles.len() * 3 {
        return Err(TriangulationError::Degenerate(
            "some edges have only one triangle".into(),
        ));
    }
    Ok((bonds, bond_triangles))
}
