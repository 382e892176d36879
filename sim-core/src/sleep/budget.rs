//! Each fragment's energy budget and the least energy that could break one of its bonds.
//!
//! Budget = internal kinetic + elastic + spin release. Energy is not created (no load acts,
//! dashpots and the fragment drag only take), and the momentum P and angular momentum L of a
//! fragment stay fixed (its bonds are internal forces; the drag acts on the motion relative to
//! the rigid one). Its rigid kinetic energy is P^2 / (2M) + L . J^-1 L / 2 with the inertia J
//! of its current shape; over every shape it can take without breaking a bond, that is at least
//! P^2 / (2M) + |L|^2 / (2 lambda), lambda a bound of J's largest eigenvalue over those shapes.
//! So the internal modes can never hold more than E_int + L . J^-1 L / 2 - |L|^2 / (2 lambda).
//!
//! lambda: J's largest eigenvalue is at most sum m_i |x_i - c|^2 + sum I_i (c the centre of
//! mass, I_i the node spins' inertia), and replacing c by any node x_0 only makes the sum
//! larger. No intact bond is longer than l0 (1 + eps_th) (beyond it breaks; bending does not
//! lengthen a bond), so |x_i - x_0| <= (1 + eps_max) g_i with g_i the rest length of the
//! shortest path of intact bonds from x_0 to node i. With x_0 the node nearest the centre:
//! lambda = (1 + eps_max)^2 sum m_i g_i^2 + sum I_i.
//!
//! Every bond's own energy is non-negative, so a fragment whose budget is below the least
//! breaking energy of each of its intact bonds cannot bring any of them to its surface.

use crate::motion::{angular_momenta, fragment_motion, NodeMotion};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// One fragment's energies (J).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FragmentBudget {
    /// The fragment's id (its smallest node index).
    pub id: u32,
    pub nodes: u32,
    /// Intact bonds inside the fragment (the force loop's work on it per step).
    pub bonds: u32,
    pub mass: f64,
    /// Kinetic energy beyond the rigid motion.
    pub internal_kinetic: f64,
    /// Elastic energy of its intact bonds.
    pub elastic: f64,
    /// L . J^-1 L / 2 - |L|^2 / (2 lambda): what a change of shape could release of its spin.
    pub spin_release: f64,
    /// internal_kinetic + elastic + spin_release.
    pub budget: f64,
    /// The least breaking energy of its intact bonds (infinite for a fragment without bonds).
    pub breaking_energy: f64,
}

/// What [`fragment_budgets`] reads of the bonds.
pub struct BondView<'a> {
    /// Node pair of every bond, its rest length and its breaking strain.
    pub ends: &'a [[u32; 2]],
    pub rest_length: &'a [f64],
    pub breaking_strain: &'a [f64],
    /// (bond, energy) of every intact bond: its elastic energy now, and the least it holds
    /// on its breaking surface.
    pub elastic: &'a [(u32, f64)],
    pub breaking: &'a [(u32, f64)],
}

/// The budget of every fragment of `labels` (fragment id per node), in order of id.
pub fn fragment_budgets(
    labels: &[u32],
    nodes: &NodeMotion,
    bonds: &BondView,
) -> Vec<FragmentBudget> {
    let n = labels.len();
    let momenta = angular_momenta(labels, nodes);
    let mut elastic = vec![0.0; n];
    let mut count = vec![0u32; n];
    let mut least = vec![f64::INFINITY; n];
    let mut eps_max = vec![0.0f64; n];
    let fragment_of = |b: u32| labels[bonds.ends[b as usize][0] as usize] as usize;
    for &(b, e) in bonds.elastic {
        let f = fragment_of(b);
        elastic[f] += e;
        count[f] += 1;
        eps_max[f] = eps_max[f].max(bonds.breaking_strain[b as usize]);
    }
    let mut nearest = vec![0.0f64; n];
    for (&(b, e), &(b2, u)) in bonds.breaking.iter().zip(bonds.elastic) {
        assert_eq!(
            b, b2,
            "elastic and breaking energies in the same bond order"
        );
        let f = fragment_of(b);
        least[f] = least[f].min(e);
        nearest[f] = nearest[f].max(u / e);
    }
    let paths = RestPaths::new(n, bonds);
    let mut members = vec![Vec::new(); n];
    for (i, &f) in labels.iter().enumerate() {
        members[f as usize].push(i);
    }
    fragment_motion(labels, nodes)
        .into_iter()
        .map(|m| {
            let f = m.id as usize;
            let (l, j) = momenta[f];
            let spin_now = if m.nodes > 1 {
                m.rigid_kinetic - m.translational_kinetic
            } else {
                0.0
            };
            let centre = DVec3::from_array(m.centre);
            let lambda = paths.inertia_bound(&members[f], centre, nodes, eps_max[f]);
            let spin_release = if lambda > 0.0 && j.determinant() != 0.0 {
                (spin_now - l.length_squared() / (2.0 * lambda)).max(0.0)
            } else {
                0.0
            };
            FragmentBudget {
                id: m.id,
                nodes: m.nodes,
                bonds: count[f],
                mass: m.mass,
                internal_kinetic: m.internal_kinetic,
                elastic: elastic[f],
                spin_release,
                budget: m.internal_kinetic + elastic[f] + spin_release,
                breaking_energy: least[f],
            }
        })
        .collect()
}

/// The intact bonds as an adjacency list with their rest lengths, for shortest paths.
struct RestPaths {
    start: Vec<usize>,
    next: Vec<(u32, f64)>,
}

impl RestPaths {
    fn new(n: usize, bonds: &BondView) -> RestPaths {
        let mut degree = vec![0usize; n + 1];
        for &(b, _) in bonds.elastic {
            for &i in &bonds.ends[b as usize] {
                degree[i as usize + 1] += 1;
            }
        }
        for i in 0..n {
            degree[i + 1] += degree[i];
        }
        let mut fill = degree.clone();
        let mut next = vec![(0u32, 0.0); degree[n]];
        for &(b, _) in bonds.elastic {
            let [i, j] = bonds.ends[b as usize];
            let l = bonds.rest_length[b as usize];
            next[fill[i as usize]] = (j, l);
            fill[i as usize] += 1;
            next[fill[j as usize]] = (i, l);
            fill[j as usize] += 1;
        }
        RestPaths {
            start: degree,
            next,
        }
    }

    /// lambda of the module doc for the fragment of nodes `members` with centre `centre`.
    fn inertia_bound(
        &self,
        members: &[usize],
        centre: DVec3,
        nodes: &NodeMotion,
        eps_max: f64,
    ) -> f64 {
        let at = |i: usize| DVec3::from_array(nodes.x[i]);
        let Some(&origin) = members.iter().min_by(|&&a, &&b| {
            at(a)
                .distance_squared(centre)
                .total_cmp(&at(b).distance_squared(centre))
        }) else {
            return 0.0;
        };
        let mut dist = std::collections::HashMap::with_capacity(members.len());
        let mut heap = BinaryHeap::new();
        dist.insert(origin, 0.0);
        heap.push(Reverse((Ordered(0.0), origin)));
        while let Some(Reverse((Ordered(d), i))) = heap.pop() {
            if dist.get(&i).is_some_and(|&known| known < d) {
                continue;
            }
            for &(j, l) in &self.next[self.start[i]..self.start[i + 1]] {
                let (j, dj) = (j as usize, d + l);
                if dist.get(&j).is_none_or(|&known| dj < known) {
                    dist.insert(j, dj);
                    heap.push(Reverse((Ordered(dj), j)));
                }
            }
        }
        let stretch = (1.0 + eps_max) * (1.0 + eps_max);
        members
            .iter()
            .map(|&i| {
                let g = dist.get(&i).copied().unwrap_or(f64::INFINITY);
                let spin = nodes.spin.map_or(0.0, |(_, inertia)| inertia[i]);
                stretch * nodes.mass[i] * g * g + spin
            })
            .sum()
    }
}

/// An f64 path length with a total order, for the heap.
#[derive(Clone, Copy, PartialEq)]
struct Ordered(f64);

impl Eq for Ordered {}

impl PartialOrd for Ordered {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Ordered {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}
