//! The beam kernel over the chunks: each chunk's bonds (four at a time where AVX2 allows, then
//! one at a time), then its nodes' translational and rotational kick-drift.

#[cfg(target_arch = "x86_64")]
use super::entry::NodeSlots;
use super::entry::{beam_entry, Acc, Inputs, Outputs};
use crate::bond::accumulate::{ready, take};
#[cfg(target_arch = "x86_64")]
use crate::bond::node_lanes::Kick;
use crate::bond::node_pass::{translate, Sums};
use crate::bond::output::ChunkOutput;
use crate::dynamics::{Evaluation, NodeUpdate, CHUNK};
use crate::load::traits::Load;
use glam::{DMat3, DQuat, DVec3};
use rayon::prelude::*;

pub(super) fn dispatch<L: Load, const DAMP: bool, const DIAG: bool>(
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
        inp.bonds.rows.len(),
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
    let clean = std::mem::replace(&mut out.slots_clean, false);
    for b in bufs.iter_mut() {
        ready(b, n, clean);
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
    if inp.vector && crate::bond::simd::lanes_available() {
        // SAFETY: AVX2 and FMA were detected.
        k = unsafe {
            super::vector::four_at_a_time::<L, DAMP, DIAG>(inp, range.clone(), &mut acc, e.half)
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
    let mut local = 0;
    while local < n {
        #[cfg(target_arch = "x86_64")]
        if let (true, NodeUpdate::KickDrift { kick, drift }) =
            (inp.vector && crate::bond::simd::lanes_available(), e.update)
        {
            let mut slots = NodeSlots {
                force: &mut force[..],
                damp: &mut damp[..],
                torque: &mut torque[..],
                torque_damp: &mut torque_damp[..],
            };
            // SAFETY: AVX2 and FMA were detected; the slots are the chunk's (n + 1 each), the
            // outputs its nodes' and the inputs the network's.
            local = unsafe {
                super::node_lanes::four_nodes::<L, DAMP, DIAG>(
                    inp,
                    first,
                    local,
                    &mut slots,
                    &mut o,
                    &mut sums,
                    &mut rotational,
                    e,
                    Kick { kick, drift },
                )
            };
        }
        // One at a time: a group the lanes left (a node turning too far for their series)
        // and the chunk's last nodes.
        let end = (local + 4).min(n);
        for local in local..end {
            let i = first + local;
            translate::<L, DAMP, DIAG>(
                &inp.nodes,
                i,
                take(&mut force[local]),
                take(&mut damp[local]),
                &mut o.x[local],
                &mut o.v[local],
                &mut sums,
                e,
            );
            let spin = Spin {
                torque: DVec3::from_array(take(&mut torque[local])),
                damping: DVec3::from_array(take(&mut torque_damp[local])),
            };
            rotational += rotate::<L, DAMP, DIAG>(inp, i, spin, &mut o, local, &mut sums, e);
        }
        local = end;
    }
    let [a, b, c2, d] = bufs;
    out.spring_acc = a;
    out.damp_acc = b;
    out.torque_acc = c2;
    out.torque_damp_acc = d;
    out.slots_clean = true;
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
