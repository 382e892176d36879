//! Fragments in motion: each fragment's centre of mass, its rigid motion (translation and
//! rotation) and what is left, its internal kinetic energy (vibration, flapping, spreading).
//!
//! For a fragment of nodes with masses m_i at x_i moving with v_i (and, for beams, spinning
//! with omega_i with inertia I_i): M = sum m_i, x_c and v_c the centre of mass and its
//! velocity, L = sum m_i r_i x u_i + I_i omega_i its angular momentum about x_c (r = x - x_c,
//! u = v - v_c), J = sum m_i (|r|^2 1 - r r^T) + I_i 1 its inertia tensor. Its rigid kinetic
//! energy is M |v_c|^2 / 2 + L . J^-1 L / 2, the largest a rigid body with the same momenta
//! could have less, and the internal kinetic energy is the rest. A single node is rigid by
//! definition (its internal energy is 0).

use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};

/// One fragment's motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FragmentMotion {
    /// The fragment's id (its smallest node index).
    pub id: u32,
    pub nodes: u32,
    pub mass: f64,
    pub centre: [f64; 3],
    pub velocity: [f64; 3],
    /// M |v_c|^2 / 2: the translation of the centre of mass (J).
    pub translational_kinetic: f64,
    /// M |v_c|^2 / 2 + L . J^-1 L / 2: translation plus the rotation about the centre of
    /// mass (J).
    pub rigid_kinetic: f64,
    /// Kinetic energy not in the rigid motion (J).
    pub internal_kinetic: f64,
}

/// The nodes' state a motion analysis reads.
pub struct NodeMotion<'a> {
    pub x: &'a [[f64; 3]],
    pub v: &'a [[f64; 3]],
    pub mass: &'a [f64],
    /// Beams: each node's angular velocity and moment of inertia.
    pub spin: Option<(&'a [DVec3], &'a [f64])>,
}

/// Per-fragment sums, first and second pass.
#[derive(Clone, Copy, Debug)]
struct Sums {
    nodes: u32,
    mass: f64,
    mx: DVec3,
    mv: DVec3,
    kinetic: f64,
    l: DVec3,
    j: DMat3,
}

impl Sums {
    /// No nodes. (glam's DMat3::default() is the identity, so the zeros are spelled out.)
    const ZERO: Sums = Sums {
        nodes: 0,
        mass: 0.0,
        mx: DVec3::ZERO,
        mv: DVec3::ZERO,
        kinetic: 0.0,
        l: DVec3::ZERO,
        j: DMat3::ZERO,
    };
}

/// Buffers reused from call to call by [`rigid_motions_dense`] (the fragment drag needs the
/// rigid motions at every step): the fragments numbered densely in order of their first node.
#[derive(Clone, Debug, Default)]
pub struct FragmentScratch {
    /// Dense index of each fragment id (`NONE` for an id that is no fragment); as long as the
    /// node count, and all `NONE` between calls.
    dense_of_id: Vec<u32>,
    /// Fragment id of each dense index.
    ids: Vec<u32>,
    /// Dense index of each node's fragment.
    node_fragment: Vec<u32>,
    sums: Vec<Sums>,
    /// Each dense fragment's centre of mass and its velocity.
    centres: Vec<(DVec3, DVec3)>,
}

/// Not a fragment (yet) in [`FragmentScratch::dense_of_id`].
const NONE: u32 = u32::MAX;

impl FragmentScratch {
    /// Dense index of node i's fragment, after a call that filled the scratch.
    pub fn node_fragment(&self, i: usize) -> usize {
        self.node_fragment[i] as usize
    }
}

/// Per-fragment sums into `sc.sums`, densely numbered (see [`FragmentScratch`]): the first
/// pass (mass, momentum, kinetic energy), then the angular momentum and inertia tensor about
/// each centre of mass. Each fragment's sums add its nodes in node order.
fn dense_sums(labels: &[u32], n: &NodeMotion, sc: &mut FragmentScratch) {
    let count = labels.len();
    if sc.dense_of_id.len() != count {
        sc.dense_of_id.clear();
        sc.dense_of_id.resize(count, NONE);
    }
    sc.ids.clear();
    sc.node_fragment.clear();
    sc.sums.clear();
    for &id in labels {
        let slot = &mut sc.dense_of_id[id as usize];
        if *slot == NONE {
            *slot = sc.ids.len() as u32;
            sc.ids.push(id);
            sc.sums.push(Sums::ZERO);
        }
        sc.node_fragment.push(*slot);
    }
    for &id in &sc.ids {
        sc.dense_of_id[id as usize] = NONE;
    }
    for i in 0..count {
        let s = &mut sc.sums[sc.node_fragment[i] as usize];
        let (x, v, m) = (
            DVec3::from_array(n.x[i]),
            DVec3::from_array(n.v[i]),
            n.mass[i],
        );
        s.nodes += 1;
        s.mass += m;
        s.mx += m * x;
        s.mv += m * v;
        s.kinetic += 0.5 * m * v.length_squared();
        if let Some((w, inertia)) = n.spin {
            s.kinetic += 0.5 * inertia[i] * w[i].length_squared();
        }
    }
    sc.centres.clear();
    sc.centres
        .extend(sc.sums.iter().map(|s| (s.mx / s.mass, s.mv / s.mass)));
    for i in 0..count {
        let f = sc.node_fragment[i] as usize;
        let s = &mut sc.sums[f];
        let (xc, vc) = sc.centres[f];
        let (m, r) = (n.mass[i], DVec3::from_array(n.x[i]) - xc);
        let u = DVec3::from_array(n.v[i]) - vc;
        s.l += m * r.cross(u);
        s.j += m * (DMat3::from_diagonal(DVec3::splat(r.length_squared())) - outer(r, r));
        if let Some((w, inertia)) = n.spin {
            s.l += inertia[i] * w[i];
            s.j += DMat3::from_diagonal(DVec3::splat(inertia[i]));
        }
    }
}

/// Per-fragment sums, indexed by fragment id (entries of ids that are no fragment have no
/// nodes).
fn fragment_sums(labels: &[u32], n: &NodeMotion) -> Vec<Sums> {
    let mut sc = FragmentScratch::default();
    dense_sums(labels, n, &mut sc);
    let mut sums = vec![Sums::ZERO; labels.len()];
    for (&id, s) in sc.ids.iter().zip(&sc.sums) {
        sums[id as usize] = *s;
    }
    sums
}

/// The rigid motion of a fragment of sums `s` (with nodes).
fn rigid(s: &Sums) -> RigidMotion {
    RigidMotion {
        centre: s.mx / s.mass,
        velocity: s.mv / s.mass,
        omega: solve(s.j, s.l),
    }
}

/// The motion of every fragment of `labels` (fragment id per node), in order of id.
pub fn fragment_motion(labels: &[u32], n: &NodeMotion) -> Vec<FragmentMotion> {
    fragment_sums(labels, n)
        .iter()
        .enumerate()
        .filter(|(_, s)| s.nodes > 0)
        .map(|(id, s)| {
            let vc = s.mv / s.mass;
            let translation = 0.5 * s.mass * vc.length_squared();
            let rigid = if s.nodes == 1 {
                s.kinetic
            } else {
                translation + 0.5 * s.l.dot(solve(s.j, s.l))
            };
            FragmentMotion {
                id: id as u32,
                nodes: s.nodes,
                mass: s.mass,
                centre: (s.mx / s.mass).to_array(),
                velocity: vc.to_array(),
                translational_kinetic: translation.min(s.kinetic),
                rigid_kinetic: rigid.min(s.kinetic),
                internal_kinetic: (s.kinetic - rigid).max(0.0),
            }
        })
        .collect()
}

/// A fragment's rigid motion: its centre of mass, that centre's velocity and the angular
/// velocity Omega = J^-1 L, so that a node at x moves rigidly with v_c + Omega x (x - x_c)
/// and spins with Omega.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RigidMotion {
    pub centre: DVec3,
    pub velocity: DVec3,
    pub omega: DVec3,
}

/// The rigid motion of every fragment, indexed by fragment id (ids that are no fragment get
/// zeros), so that `rigid[labels[i]]` is node i's.
pub fn rigid_motions(labels: &[u32], n: &NodeMotion) -> Vec<RigidMotion> {
    fragment_sums(labels, n)
        .iter()
        .map(|s| {
            if s.nodes == 0 {
                return RigidMotion::default();
            }
            rigid(s)
        })
        .collect()
}

/// [`rigid_motions`] densely numbered, with reused buffers: `out[sc.node_fragment(i)]` is
/// node i's fragment's rigid motion (the same values as `rigid_motions(..)[labels[i]]`).
pub fn rigid_motions_dense(
    labels: &[u32],
    n: &NodeMotion,
    sc: &mut FragmentScratch,
    out: &mut Vec<RigidMotion>,
) {
    dense_sums(labels, n, sc);
    out.clear();
    out.extend(sc.sums.iter().map(rigid));
}

/// Each fragment's angular momentum L about its centre of mass and its inertia tensor J (node
/// spins included), indexed by fragment id (ids that are no fragment get zeros).
pub fn angular_momenta(labels: &[u32], n: &NodeMotion) -> Vec<(DVec3, DMat3)> {
    fragment_sums(labels, n)
        .iter()
        .map(|s| (s.l, s.j))
        .collect()
}

/// The fragments' internal kinetic energy summed.
pub fn internal_kinetic_energy(labels: &[u32], n: &NodeMotion) -> f64 {
    fragment_motion(labels, n)
        .iter()
        .map(|f| f.internal_kinetic)
        .sum()
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// J^-1 L for a symmetric positive semi-definite J: a fragment of point masses on a line has
/// no inertia about it (and no angular momentum about it), so J is regularised by 1e-9 of its
/// trace, which leaves the other directions as they are.
fn solve(j: DMat3, l: DVec3) -> DVec3 {
    let trace = j.x_axis.x + j.y_axis.y + j.z_axis.z;
    if trace <= 0.0 {
        return DVec3::ZERO;
    }
    (j + DMat3::from_diagonal(DVec3::splat(1e-9 * trace))).inverse() * l
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rigidly moving and turning body has no internal energy; the same body also breathing
    /// (moving apart from its centre) has exactly the breathing's kinetic energy inside.
    #[test]
    fn rigid_motion_is_not_internal_and_breathing_is() {
        let x: Vec<[f64; 3]> = (0..20)
            .map(|k| {
                let t = k as f64;
                [t.sin(), (1.3 * t).cos(), 0.1 * t]
            })
            .collect();
        let mass: Vec<f64> = (0..20).map(|k| 1.0 + 0.1 * k as f64).collect();
        let (vt, omega) = (DVec3::new(0.3, -0.1, 0.2), DVec3::new(0.5, 0.2, -0.4));
        let rigid: Vec<[f64; 3]> = x
            .iter()
            .map(|&p| (vt + omega.cross(DVec3::from_array(p))).to_array())
            .collect();
        let labels = vec![0u32; 20];
        let m = NodeMotion {
            x: &x,
            v: &rigid,
            mass: &mass,
            spin: None,
        };
        let f = fragment_motion(&labels, &m);
        assert_eq!(f.len(), 1);
        let total: f64 = rigid
            .iter()
            .zip(&mass)
            .map(|(v, m)| 0.5 * m * DVec3::from_array(*v).length_squared())
            .sum();
        assert!((f[0].rigid_kinetic / total - 1.0).abs() < 1e-7);
        let translation =
            0.5 * mass.iter().sum::<f64>() * DVec3::from_array(f[0].velocity).length_squared();
        assert!((f[0].translational_kinetic / translation - 1.0).abs() < 1e-12);
        assert!(
            f[0].translational_kinetic < 0.99 * f[0].rigid_kinetic,
            "it turns too"
        );
        assert!(f[0].internal_kinetic < 1e-7 * total);
        // Breathing about the centre of mass carries no momentum and no angular momentum.
        let xc = DVec3::from_array(f[0].centre);
        let breathing: Vec<[f64; 3]> = x
            .iter()
            .zip(&rigid)
            .map(|(&p, &v)| (DVec3::from_array(v) + 0.2 * (DVec3::from_array(p) - xc)).to_array())
            .collect();
        let e_breath: f64 = x
            .iter()
            .zip(&mass)
            .map(|(&p, m)| 0.5 * m * (0.2 * (DVec3::from_array(p) - xc)).length_squared())
            .sum();
        let m = NodeMotion {
            x: &x,
            v: &breathing,
            mass: &mass,
            spin: None,
        };
        let f = fragment_motion(&labels, &m);
        assert!(
            (f[0].internal_kinetic / e_breath - 1.0).abs() < 1e-6,
            "{}",
            f[0].internal_kinetic
        );
    }

    /// Over all fragments, the masses, the momenta M v_c and the kinetic energies (rigid plus
    /// internal) add up to the nodes' totals, spins included; translation is part of the rigid
    /// motion.
    #[test]
    fn sums_over_fragments_are_the_totals() {
        let n = 40;
        let wave = |k: usize, a: f64| (a * k as f64).sin();
        let x: Vec<[f64; 3]> = (0..n)
            .map(|k| [wave(k, 1.1), wave(k, 0.7), wave(k, 0.3)])
            .collect();
        let v: Vec<[f64; 3]> = (0..n)
            .map(|k| [wave(k, 2.3), wave(k, 1.9) - 0.5, wave(k, 0.9)])
            .collect();
        let mass: Vec<f64> = (0..n).map(|k| 1.0 + 0.5 * wave(k, 3.1)).collect();
        let w: Vec<DVec3> = (0..n)
            .map(|k| DVec3::new(wave(k, 0.2), wave(k, 0.4), wave(k, 0.6)))
            .collect();
        let inertia: Vec<f64> = (0..n).map(|k| 0.01 * (1.0 + wave(k, 1.7).abs())).collect();
        // Fragments {0..9}, {10..29}, {30}, {31..39}.
        let labels: Vec<u32> = (0..n as u32)
            .map(|k| match k {
                0..=9 => 0,
                10..=29 => 10,
                30 => 30,
                _ => 31,
            })
            .collect();
        let m = NodeMotion {
            x: &x,
            v: &v,
            mass: &mass,
            spin: Some((&w, &inertia)),
        };
        let f = fragment_motion(&labels, &m);
        assert_eq!(f.iter().map(|f| f.id).collect::<Vec<_>>(), [0, 10, 30, 31]);
        assert_eq!(f.iter().map(|f| f.nodes).sum::<u32>(), n as u32);
        let total_mass: f64 = mass.iter().sum();
        let momentum: DVec3 = (0..n).map(|i| mass[i] * DVec3::from_array(v[i])).sum();
        let kinetic: f64 = (0..n)
            .map(|i| {
                0.5 * mass[i] * DVec3::from_array(v[i]).length_squared()
                    + 0.5 * inertia[i] * w[i].length_squared()
            })
            .sum();
        let sum_mass: f64 = f.iter().map(|f| f.mass).sum();
        let sum_momentum: DVec3 = f
            .iter()
            .map(|f| f.mass * DVec3::from_array(f.velocity))
            .sum();
        let sum_kinetic: f64 = f.iter().map(|f| f.rigid_kinetic + f.internal_kinetic).sum();
        assert!((sum_mass - total_mass).abs() < 1e-12 * total_mass);
        assert!((sum_momentum - momentum).length() < 1e-12 * total_mass);
        assert!((sum_kinetic - kinetic).abs() < 1e-12 * kinetic);
        for g in &f {
            assert!(g.translational_kinetic <= g.rigid_kinetic);
            assert!(g.internal_kinetic > 0.0 || g.nodes == 1, "{g:?}");
        }
    }

    /// Two nodes flying apart along their line: all of it internal; a lone node: none.
    #[test]
    fn a_pair_flying_apart_is_internal_and_a_single_node_is_rigid() {
        let x = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [5.0, 5.0, 5.0]];
        let v = [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [3.0, 0.0, 0.0]];
        let mass = [1.0, 1.0, 2.0];
        let m = NodeMotion {
            x: &x,
            v: &v,
            mass: &mass,
            spin: None,
        };
        let f = fragment_motion(&[0, 0, 2], &m);
        assert_eq!(f.len(), 2);
        assert!((f[0].internal_kinetic - 1.0).abs() < 1e-9 && f[0].rigid_kinetic < 1e-9);
        assert_eq!(f[1].internal_kinetic, 0.0);
        assert!((f[1].rigid_kinetic - 9.0).abs() < 1e-12);
    }
}
