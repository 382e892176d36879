//! Crack diagnostics: whether the broken bonds form cracks between fragments or diffuse damage
//! inside them.
//!
//! - broken fraction: broken bonds over all bonds;
//! - boundary fraction: the share of broken bonds whose two nodes end in different fragments
//!   (a crack that separates; a broken bond inside a fragment is damage that did not);
//! - crack clusters: broken bonds joined through the triangles they share (two edges of one
//!   triangle touch), their number and sizes;
//! - break times: from the first break to 50 % and to 90 % of all breaks (a crack that grows
//!   spreads its breaks over time; diffuse damage breaks everything at once).

use crate::geometry::Mesh;
use crate::speed_stats::TipSpeedStats;
use serde::{Deserialize, Serialize};

/// A bond that broke, in the order of breaking.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BrokenBond {
    pub bond: u32,
    pub step: u64,
    pub time: f64,
}

/// The crack diagnostics of a broken state.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CrackStats {
    pub broken_bonds: u64,
    pub broken_fraction: f64,
    /// Share of the broken bonds between two different fragments (0 with no broken bond).
    pub boundary_fraction: f64,
    /// Number of crack clusters.
    pub clusters: u64,
    /// Broken bonds in the largest cluster.
    pub largest_cluster: u64,
    /// Number of clusters of size 1, 2-3, 4-7, 8-15, ... (bin k holds sizes 2^k ..= 2^(k+1) - 1).
    pub cluster_size_histogram: Vec<u64>,
    /// Time of the first break (R/c), if any.
    pub first_break: Option<f64>,
    /// Time from the first break until half and until 90 % of all breaks had happened (R/c).
    pub time_to_half: Option<f64>,
    pub time_to_90: Option<f64>,
    /// The crack tips' speeds, pooled over the breaks (`None` without a measured tip; filled
    /// in by the run's summary, from its crack events).
    #[serde(default)]
    pub tip_speed: Option<TipSpeedStats>,
}

/// Reused buffers of the cluster labelling (a union-find over the broken bonds).
#[derive(Clone, Debug, Default)]
pub struct ClusterScratch {
    /// Per triangle: the first broken bond seen on it (u32::MAX: none yet).
    first_on_triangle: Vec<u32>,
    /// Union-find parent per broken bond (indices into the broken list).
    parent: Vec<u32>,
    roots: usize,
}

const NONE: u32 = u32::MAX;

impl ClusterScratch {
    fn find(&mut self, mut a: u32) -> u32 {
        while self.parent[a as usize] != a {
            let p = self.parent[a as usize];
            self.parent[a as usize] = self.parent[p as usize];
            a = self.parent[a as usize];
        }
        a
    }

    /// The number of crack clusters of `broken` (a running simulation counts them at every
    /// labelling, reusing the buffers).
    pub fn count(&mut self, mesh: &Mesh, broken: &[BrokenBond]) -> usize {
        self.label(mesh, broken);
        self.roots
    }

    /// Joins the broken bonds that share a triangle; afterwards `parent` holds each one's root.
    fn label(&mut self, mesh: &Mesh, broken: &[BrokenBond]) {
        self.first_on_triangle.clear();
        self.first_on_triangle.resize(mesh.triangles.len(), NONE);
        self.parent.clear();
        self.parent.extend(0..broken.len() as u32);
        for (k, b) in broken.iter().enumerate() {
            for &t in &mesh.bond_triangles[b.bond as usize] {
                let seen = self.first_on_triangle[t as usize];
                if seen == NONE {
                    self.first_on_triangle[t as usize] = k as u32;
                } else {
                    let (ra, rb) = (self.find(k as u32), self.find(seen));
                    if ra != rb {
                        self.parent[ra.max(rb) as usize] = ra.min(rb);
                    }
                }
            }
        }
        self.roots = 0;
        for k in 0..broken.len() as u32 {
            let r = self.find(k);
            self.parent[k as usize] = r;
            if r == k {
                self.roots += 1;
            }
        }
    }
}

/// Share of the broken bonds whose nodes carry different fragment labels.
pub fn boundary_fraction(mesh: &Mesh, broken: &[BrokenBond], labels: &[u32]) -> f64 {
    if broken.is_empty() {
        return 0.0;
    }
    let between = broken
        .iter()
        .filter(|b| {
            let [i, j] = mesh.bonds[b.bond as usize];
            labels[i as usize] != labels[j as usize]
        })
        .count();
    between as f64 / broken.len() as f64
}

impl CrackStats {
    /// The diagnostics of the broken bonds `broken` (in order of breaking) under the fragment
    /// labels `labels`; times in units of `transit_time`.
    pub fn new(mesh: &Mesh, broken: &[BrokenBond], labels: &[u32], transit_time: f64) -> Self {
        let mut scratch = ClusterScratch::default();
        scratch.label(mesh, broken);
        let mut sizes = vec![0u64; broken.len()];
        for &r in &scratch.parent {
            sizes[r as usize] += 1;
        }
        let mut histogram = Vec::new();
        let mut largest = 0;
        for &s in sizes.iter().filter(|&&s| s > 0) {
            largest = largest.max(s);
            let bin = (63 - s.leading_zeros()) as usize;
            if histogram.len() <= bin {
                histogram.resize(bin + 1, 0);
            }
            histogram[bin] += 1;
        }
        let t = |q: f64| -> Option<f64> {
            let first = broken.first()?.time;
            let k = ((q * broken.len() as f64).ceil() as usize).clamp(1, broken.len()) - 1;
            Some((broken[k].time - first) / transit_time)
        };
        CrackStats {
            broken_bonds: broken.len() as u64,
            broken_fraction: broken.len() as f64 / mesh.bonds.len().max(1) as f64,
            boundary_fraction: boundary_fraction(mesh, broken, labels),
            clusters: scratch.roots as u64,
            largest_cluster: largest,
            cluster_size_histogram: histogram,
            first_break: broken.first().map(|b| b.time / transit_time),
            time_to_half: t(0.5),
            time_to_90: t(0.9),
            tip_speed: None,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::fragments::label_fragments;
    use crate::geometry::Placement;

    /// A log that breaks `bonds` in this order, one per step (also the crack events' tests').
    pub(crate) fn broken(bonds: &[u32]) -> Vec<BrokenBond> {
        bonds
            .iter()
            .enumerate()
            .map(|(k, &bond)| BrokenBond {
                bond,
                step: k as u64,
                time: k as f64,
            })
            .collect()
    }

    /// A great circle of broken bonds cuts the sphere in two: every broken bond is on the
    /// boundary and they form one cluster; scattered single breaks are clusters of one
    /// inside one fragment.
    #[test]
    fn a_cut_is_one_boundary_cluster_and_scattered_breaks_are_not() {
        let mesh = Mesh::generate(2000, 1.0, Placement::PoissonDisk, 0.5, 4).unwrap();
        let cut: Vec<u32> = (0..mesh.bonds.len() as u32)
            .filter(|&b| {
                let [i, j] = mesh.bonds[b as usize];
                (mesh.positions[i as usize][2] > 0.0) != (mesh.positions[j as usize][2] > 0.0)
            })
            .collect();
        let log = broken(&cut);
        let mut intact = vec![true; mesh.bonds.len()];
        for &b in &cut {
            intact[b as usize] = false;
        }
        let labels = label_fragments(mesh.n_nodes(), &mesh.bonds, &intact);
        let s = CrackStats::new(&mesh, &log, &labels, 1.0);
        assert_eq!(s.boundary_fraction, 1.0);
        assert_eq!(s.clusters, 1, "a closed cut is one crack");
        assert_eq!(s.largest_cluster, cut.len() as u64);
        assert_eq!(s.time_to_half, Some((cut.len().div_ceil(2) - 1) as f64));

        // Bonds far apart (no shared triangle), none of them separating anything.
        let mut scattered: Vec<u32> = Vec::new();
        let mut used = vec![false; mesh.triangles.len()];
        for b in 0..mesh.bonds.len() as u32 {
            let [t1, t2] = mesh.bond_triangles[b as usize];
            let near = |t: u32| mesh.triangles[t as usize].iter().any(|_| used[t as usize]);
            if !near(t1) && !near(t2) && b % 7 == 0 {
                used[t1 as usize] = true;
                used[t2 as usize] = true;
                scattered.push(b);
            }
        }
        let mut intact = vec![true; mesh.bonds.len()];
        for &b in &scattered {
            intact[b as usize] = false;
        }
        let labels = label_fragments(mesh.n_nodes(), &mesh.bonds, &intact);
        let s = CrackStats::new(&mesh, &broken(&scattered), &labels, 1.0);
        assert_eq!(s.boundary_fraction, 0.0);
        assert_eq!(s.clusters, scattered.len() as u64);
        assert_eq!(s.cluster_size_histogram, vec![scattered.len() as u64]);
    }
}
