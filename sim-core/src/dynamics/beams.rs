//! The beam network: each bond an elastic Timoshenko beam between two nodes that carry an
//! orientation (coefficients in [`crate::model::beams`]), as a [`ForceField`].
//!
//! Co-rotational form. For a bond from node a (the lower index) to node b, with the current
//! chord e = (x_b - x_a) / L and each node's rotation R, the bond's rest direction e0 and rest
//! normal n0 turn with the nodes into t = R e0 and n = R n0. The ends' bending rotations against
//! the chord are phi = e x t (|phi| = the sine of the bending angle), the twist is
//! psi = (n_a x n_b) . e. In the frame n^ (the mean of n_a and n_b, perpendicular to e) and
//! b^ = e x n^, the energy is
//!   U = k (L - l0)^2 / 2 + sum over a in {n^, b^} of (c1 phi_a,a^2 + 2 c2 phi_a,a phi_b,a +
//!       c1 phi_b,a^2) / 2 + G J / l0 psi^2 / 2,
//! and the forces and torques are its exact derivatives with the frame held fixed (its own
//! turning enters at second order in the bending angles): torque on a node
//! tau = -sum_a M_a (t x (a x e)) - T (...), force from the bending
//! F_b = -F_a = -(I - e e^T) dU/de / L with dU/de = sum_a M_a (t x a) + T (n_a x n_b). For small
//! angles this is the Timoshenko beam's stiffness matrix (tested against beam theory).
//!
//! Breaking: (eps / eps_th)^2 + max(|phi_a|, |phi_b|) / theta_th >= 1 with eps = L / l0 - 1
//! counted in tension only. The bond's energy at x_{n-1/2} (orientations turned back by half a
//! step) is booked as released.
//!
//! The chunk scheme is the spring kernel's (see [`super::kernel`]): a bond inside a chunk is
//! evaluated once, a bond between chunks by both, each in the lower -> higher frame, so both
//! compute the same numbers bit for bit.

use super::beam_bond::{beam_entry, Acc, Inputs};
use super::bonds::BondTable;

use super::kernel::{ChunkOutput, CHUNK};
use super::node::{translate, NodeView, Sums};
use super::state::Rotations;
use super::State;
use crate::geometry::voronoi::V3;
use crate::integrator::{Evaluation, ForceField, NodeUpdate};
use crate::load::{AnyLoad, Impact, Load};
use crate::model::Model;
use glam::{DMat3, DQuat, DVec3};
use rayon::prelude::*;

/// The forces of a beam network under a load, for one step.
pub struct BeamForces<'a> {
    pub bonds: &'a BondTable,
    pub load: &'a AnyLoad,
    pub model: &'a Model,
    pub outs: &'a mut [ChunkOutput],
    /// Whether any dashpot (axial or rotational) acts.
    pub damping: bool,
    /// Whether the kernel may use its AVX2 path.
    pub vector: bool,
}

impl BeamForces<'_> {
    fn run<L: Load>(&mut self, load: &L, st: &mut State, e: Evaluation) {
        let sections = self.model.beams.as_ref().expect("a beam model");
        let rot = st.rot.as_mut().expect("beams need node orientations");
        let Rotations {
            q,
            m,
            w,
            q_at_forces,
            m_at_forces,
            w_work,
        } = rot;
        let inp = Inputs {
            bonds: self.bonds,
            vector: self.vector,
            nodes: NodeView {
                load,
                mass: &self.model.mass,
                inv_mass: &self.model.inv_mass,
                x: &st.x,
                v: &st.v,
            },
            inv_inertia: &sections.inv_inertia,
            inertia: &sections.inertia,
            m,
            q,
            w,
        };
        let out = Outputs {
            x: &mut st.x_at_forces,
            v: &mut st.v_work,
            q: q_at_forces,
            m: m_at_forces,
            w: w_work,
        };
        match (self.damping, e.diagnostics) {
            (false, false) => dispatch::<L, false, false>(&inp, out, self.outs, e),
            (false, true) => dispatch::<L, false, true>(&inp, out, self.outs, e),
            (true, false) => dispatch::<L, true, false>(&inp, out, self.outs, e),
            (true, true) => dispatch::<L, true, true>(&inp, out, self.outs, e),
        }
    }
}

impl ForceField for BeamForces<'_> {
    fn evaluate(&mut self, st: &mut State, e: Evaluation) {
        match self.load {
            AnyLoad::Pressure(p) if p.pressure != 0.0 => self.run(p, st, e),
            AnyLoad::Plate(p) => self.run(p, st, e),
            _ => self.run(&Impact::new(0.0), st, e),
        }
    }

    /// Beams are integrated by velocity Verlet only, which needs no force jumps.
    fn broken_bond_accelerations(&self, _st: &State, _lost: &mut dyn FnMut(usize, V3)) {}
}

/// The kernel's output buffers.
struct Outputs<'a> {
    x: &'a mut [V3],
    v: &'a mut [V3],
    q: &'a mut [DQuat],
    m: &'a mut [DMat3],
    w: &'a mut [DVec3],
}

fn dispatch<L: Load, const DAMP: bool, const DIAG: bool>(
    inp: &Inputs<L>,
    o: Outputs,
    outs: &mut [ChunkOutput],
    e: Evaluation,
) {
    assert_eq!(
        inp.bonds.chunk, CHUNK,
        "bond table built for another chunking"
    );
    assert_eq!(
        inp.bonds.beam.len(),
        inp.bonds.entries.len(),
        "a beam table"
    );
    o.x.par_chunks_mut(CHUNK)
        .zip(o.v.par_chunks_mut(CHUNK))
        .zip(o.q.par_chunks_mut(CHUNK))
        .zip(o.m.par_chunks_mut(CHUNK))
        .zip(o.w.par_chunks_mut(CHUNK))
        .zip(outs.par_iter_mut())
        .enumerate()
        .for_each(|(c, (((((x, v), q), m), w), out))| {
            out.reset();
            let o = Outputs { x, v, q, m, w };
            chunk::<L, DAMP, DIAG>(inp, c, o, out, e);
        });
}

fn chunk<L: Load, const DAMP: bool, const DIAG: bool>(
    inp: &Inputs<L>,
    c: usize,
    mut o: Outputs,
    out: &mut ChunkOutput,
    e: Evaluation,
) {
    let n = o.x.len();
    let first = c * CHUNK;
    let mut bufs = [
        std::mem::take(&mut out.spring_acc),
        std::mem::take(&mut out.damp_acc),
        std::mem::take(&mut out.torque_acc),
        std::mem::take(&mut out.torque_damp_acc),
    ];
    for b in bufs.iter_mut() {
        b.clear();
        b.resize(n + 1, [0.0; 3]);
    }
    let [force, damp, torque, torque_damp] = &mut bufs;
    let mut acc = Acc {
        first,
        force,
        damp,
        torque,
        torque_damp,
        elastic: 0.0,
        broken: &mut out.broken,
        softened: &mut out.softened,
    };
    let range = inp.bonds.chunk_entries(c);
    let mut k = range.start;
    #[cfg(target_arch = "x86_64")]
    if inp.vector && std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: AVX2 was detected.
        k = unsafe {
            super::beams_avx::four_at_a_time::<L, DAMP, DIAG>(inp, range.clone(), &mut acc, e.half)
        };
    }
    for k in k..range.end {
        beam_entry::<L, DAMP, DIAG>(inp, k, &mut acc, e.half);
    }
    let mut sums = Sums {
        elastic: acc.elastic,
        ..Sums::default()
    };
    let mut rotational = 0.0;
    for local in 0..n {
        let i = first + local;
        translate::<L, DAMP, DIAG>(
            &inp.nodes,
            i,
            force[local],
            damp[local],
            &mut o.x[local],
            &mut o.v[local],
            &mut sums,
            e,
        );
        let spin = Spin {
            torque: DVec3::from_array(torque[local]),
            damping: DVec3::from_array(torque_damp[local]),
        };
        rotational += rotate::<L, DAMP, DIAG>(inp, i, spin, &mut o, local, &mut sums, e);
    }
    let [a, b, c2, d] = bufs;
    out.spring_acc = a;
    out.damp_acc = b;
    out.torque_acc = c2;
    out.torque_damp_acc = d;
    out.work = sums.work;
    out.dissipated = sums.dissipated;
    out.kinetic = sums.kinetic;
    out.rotational = rotational;
    out.elastic = sums.elastic;
    out.radius_sum = sums.radius_sum;
    out.non_finite = !sums.finite;
}

/// The bonds' elastic and dashpot torques on a node.
struct Spin {
    torque: DVec3,
    damping: DVec3,
}

/// The rotational kick-drift of node i (`local` in the chunk); returns its rotational kinetic
/// energy on diagnostic steps.
#[inline(always)]
fn rotate<L, const DAMP: bool, const DIAG: bool>(
    inp: &Inputs<L>,
    i: usize,
    s: Spin,
    o: &mut Outputs,
    local: usize,
    sums: &mut Sums,
    e: Evaluation,
) -> f64 {
    let w = inp.w[i];
    let alpha = (s.torque + s.damping) * inp.inv_inertia[i];
    let mut energy = 0.0;
    if DAMP || DIAG {
        let ws = w + alpha * e.half;
        if DAMP {
            sums.dissipated -= s.damping.dot(ws) * e.dt;
        }
        if DIAG {
            energy = 0.5 * inp.inertia[i] * ws.length_squared();
        }
    }
    let NodeUpdate::KickDrift { kick, drift } = e.update else {
        unreachable!("beams are integrated by velocity Verlet");
    };
    let wn = w + alpha * kick;
    let qn = (turn(wn * drift) * inp.q[i]).normalize();
    if DIAG {
        sums.finite &= wn.is_finite() && qn.is_finite();
    }
    o.w[local] = wn;
    o.q[local] = qn;
    o.m[local] = DMat3::from_quat(qn);
    energy
}

/// The rotation by the vector `theta` (angle |theta| about its direction) as a quaternion:
/// (cos(a), sin(a) theta / |theta|) with a = |theta| / 2. A step turns a node by far less than
/// 0.01 rad, where the Taylor series to a^6 is exact to round-off and much cheaper than sin
/// and cos.
#[inline(always)]
fn turn(theta: DVec3) -> DQuat {
    let s = 0.25 * theta.length_squared();
    if s < 1e-4 {
        let cos = 1.0 - s * (0.5 - s * (1.0 / 24.0 - s / 720.0));
        let sinc = 1.0 - s * (1.0 / 6.0 - s * (1.0 / 120.0 - s / 5040.0));
        let v = 0.5 * sinc * theta;
        DQuat::from_xyzw(v.x, v.y, v.z, cos)
    } else {
        DQuat::from_scaled_axis(theta)
    }
}
