//! fragments.json: the fragments of a run's final state, for studies of fragment masses and
//! velocities (their distributions, mass against velocity) in other tools. Per node its
//! fragment id; per fragment its nodes, mass, centre of mass and its velocity, the kinetic
//! energy of its rigid motion (translation of the centre of mass plus rotation about it) and
//! its internal kinetic energy (the rest: vibration, flapping, spreading; see
//! [`sim_core::motion`]); the totals over all nodes, so that a reader can check the sums.
//! `shellfrag run` and the server write the same file ([`run_fragments`]).

use serde::{Deserialize, Serialize};
use sim_core::motion::{fragment_motion, FragmentMotion, NodeMotion};
use sim_core::{BrokenBond, Simulation};

/// The file's content. Energies in J, masses in kg, lengths in m, times in s (the config's
/// units: natural ones for a dimensionless config).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FragmentsFile {
    pub n_nodes: usize,
    pub n_bonds: usize,
    pub n_fragments: usize,
    /// Fragment id of every node (the smallest node index of its fragment).
    pub fragment_ids: Vec<u32>,
    /// Bond indices in the order they broke.
    pub broken_bonds: Vec<u32>,
    /// Sums over the nodes, not over the fragments.
    pub totals: Totals,
    /// Largest first (ties by id).
    pub fragments: Vec<Fragment>,
}

/// Mass, momentum and kinetic energy (translation plus the nodes' spin) of all nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Totals {
    pub mass: f64,
    pub momentum: [f64; 3],
    pub kinetic: f64,
}

/// One fragment: its motion ([`FragmentMotion`]: id, node count, mass, centre of mass and
/// its velocity, translational, rigid and internal kinetic energy; see [`sim_core::motion`]),
/// the rotational part of the rigid energy and its nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fragment {
    #[serde(flatten)]
    pub motion: FragmentMotion,
    /// Kinetic energy of the rigid rotation about the centre of mass: rigid_kinetic -
    /// translational_kinetic.
    pub rotational_kinetic: f64,
    /// Its nodes' indices, ascending.
    pub node_indices: Vec<u32>,
}

impl Fragment {
    fn new(m: &FragmentMotion, node_indices: Vec<u32>) -> Fragment {
        Fragment {
            motion: m.clone(),
            rotational_kinetic: (m.rigid_kinetic - m.translational_kinetic).max(0.0),
            node_indices,
        }
    }
}

/// The fragments of `labels` (fragment id per node) moving as `nodes` say.
pub fn fragments_file(
    labels: &[u32],
    nodes: &NodeMotion,
    broken: &[BrokenBond],
    n_bonds: usize,
) -> FragmentsFile {
    let motion = fragment_motion(labels, nodes);
    // Node lists by fragment: a fragment's id is a node index, so a table by id finds it.
    let mut slot = vec![usize::MAX; labels.len()];
    for (k, m) in motion.iter().enumerate() {
        slot[m.id as usize] = k;
    }
    let mut members: Vec<Vec<u32>> = motion
        .iter()
        .map(|m| Vec::with_capacity(m.nodes as usize))
        .collect();
    for (i, &l) in labels.iter().enumerate() {
        members[slot[l as usize]].push(i as u32);
    }
    let mut fragments: Vec<Fragment> = motion
        .iter()
        .zip(members)
        .map(|(m, list)| Fragment::new(m, list))
        .collect();
    fragments.sort_by(|a, b| {
        let (a, b) = (&a.motion, &b.motion);
        b.mass.total_cmp(&a.mass).then(a.id.cmp(&b.id))
    });
    FragmentsFile {
        n_nodes: labels.len(),
        n_bonds,
        n_fragments: fragments.len(),
        fragment_ids: labels.to_vec(),
        broken_bonds: broken.iter().map(|b| b.bond).collect(),
        totals: totals(nodes),
        fragments,
    }
}

fn totals(n: &NodeMotion) -> Totals {
    let mut t = Totals {
        mass: 0.0,
        momentum: [0.0; 3],
        kinetic: 0.0,
    };
    for (i, (v, &m)) in n.v.iter().zip(n.mass).enumerate() {
        t.mass += m;
        for (p, vk) in t.momentum.iter_mut().zip(v) {
            *p += m * vk;
        }
        t.kinetic += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if let Some((w, inertia)) = n.spin {
            t.kinetic += 0.5 * inertia[i] * w[i].length_squared();
        }
    }
    t
}

/// fragments.json text of a simulation's current state (its last frame).
pub fn run_fragments(sim: &mut Simulation) -> Vec<u8> {
    let labels = sim.fragment_ids().to_vec();
    let file = fragments_file(
        &labels,
        &sim.node_motion(),
        sim.broken_log(),
        sim.mesh().bonds.len(),
    );
    serde_json::to_vec(&file).expect("fragments serialise")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Node lists, order (largest first) and totals of three fragments; the energies split as
    /// rigid = translational + rotational.
    #[test]
    fn fragments_list_their_nodes_largest_first_with_totals() {
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [5.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
        ];
        let v = [
            [0.0, -1.0, 0.0],
            [0.0, 1.0, 0.0],
            [3.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mass = [1.0, 1.0, 0.5, 2.0];
        let nodes = NodeMotion {
            x: &x,
            v: &v,
            mass: &mass,
            spin: None,
        };
        let f = fragments_file(&[0, 0, 2, 0], &nodes, &[], 5);
        assert_eq!(f.n_fragments, 2);
        assert_eq!(f.fragments[0].node_indices, [0, 1, 3]);
        assert_eq!(f.fragments[1].node_indices, [2]);
        assert_eq!((f.fragments[0].motion.id, f.fragments[1].motion.id), (0, 2));
        assert_eq!(f.totals.mass, 4.5);
        assert_eq!(f.totals.momentum, [1.5, 0.0, 2.0]);
        assert_eq!(f.totals.kinetic, 0.5 + 0.5 + 2.25 + 1.0);
        for g in &f.fragments {
            let split = g.motion.translational_kinetic + g.rotational_kinetic;
            assert!((split - g.motion.rigid_kinetic).abs() < 1e-12);
        }
        // The pair 0-1 spins about its centre: rotation, not translation or internal.
        assert!(f.fragments[0].rotational_kinetic > 0.1);
        let text = serde_json::to_string(&f).unwrap();
        let back: FragmentsFile = serde_json::from_str(&text).unwrap();
        assert_eq!(back, f);
    }
}
