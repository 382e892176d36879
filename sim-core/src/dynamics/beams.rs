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

use super::bonds::{BeamEntry, BondTable, Entry};
use super::kernel::{add, dashpot_force, energy_fraction, slots, sub, ChunkOutput, CHUNK};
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
}

/// What the beam kernel reads.
struct Inputs<'a, L> {
    bonds: &'a BondTable,
    nodes: NodeView<'a, L>,
    inv_inertia: &'a [f64],
    inertia: &'a [f64],
    m: &'a [DMat3],
    q: &'a [DQuat],
    w: &'a [DVec3],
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

/// The accumulators of a chunk's bond loop (see the spring kernel's `BondSums`).
struct Acc<'a> {
    first: usize,
    force: &'a mut [V3],
    damp: &'a mut [V3],
    torque: &'a mut [V3],
    torque_damp: &'a mut [V3],
    elastic: f64,
    broken: &'a mut Vec<(u32, f64)>,
    softened: &'a mut Vec<(u32, f64, f64)>,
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
    for k in inp.bonds.chunk_entries(c) {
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

/// A bond's state in its lower -> higher frame.
struct Geometry {
    /// Chord x_b - x_a, its length and its inverse, and its direction.
    d: DVec3,
    len: f64,
    inv_len: f64,
    e: DVec3,
    /// The rest direction and normal as each node has turned them.
    ta: DVec3,
    tb: DVec3,
    na: DVec3,
    nb: DVec3,
    /// e . t of both ends: |phi|^2 = |e x t|^2 = 1 - (e . t)^2.
    ca: f64,
    cb: f64,
}

#[inline(always)]
fn geometry(bm: &BeamEntry, xa: DVec3, xb: DVec3, ra: &DMat3, rb: &DMat3) -> Geometry {
    let d = xb - xa;
    let len = d.length();
    let inv_len = 1.0 / len;
    let e = d * inv_len;
    let (e0, n0) = (DVec3::from_array(bm.axis), DVec3::from_array(bm.normal));
    let (ta, tb) = (*ra * e0, *rb * e0);
    Geometry {
        d,
        len,
        inv_len,
        e,
        ta,
        tb,
        na: *ra * n0,
        nb: *rb * n0,
        ca: e.dot(ta),
        cb: e.dot(tb),
    }
}

/// Whether the breaking rule (eps / eps_th)^2 + max(|phi_a|, |phi_b|) / theta_th >= 1 holds,
/// without a square root: with r = 1 - (eps / eps_th)^2, broken iff r <= 0 or
/// max |phi|^2 >= (r theta_th)^2.
#[inline(always)]
fn breaks(g: &Geometry, bm: &BeamEntry) -> bool {
    let strain = (g.len / bm.rest_length - 1.0).max(0.0) * bm.inv_strain_threshold;
    let room = 1.0 - strain * strain;
    let bend2 = (1.0 - g.ca * g.ca).max(1.0 - g.cb * g.cb);
    room <= 0.0 || bend2 * bm.inv_bending_threshold * bm.inv_bending_threshold >= room * room
}

/// The breaking rule's left-hand side g = (eps / eps_th)^2 + max(|phi_a|, |phi_b|) /
/// theta_th (the softening law's measure of how far past its threshold a bond is).
#[inline(always)]
fn criterion(g: &Geometry, bm: &BeamEntry) -> f64 {
    let strain = (g.len / bm.rest_length - 1.0).max(0.0) * bm.inv_strain_threshold;
    let bend2 = (1.0 - g.ca * g.ca).max(1.0 - g.cb * g.cb).max(0.0);
    strain * strain + bend2.sqrt() * bm.inv_bending_threshold
}

/// The elastic loads of a bond: the force on its lower node (the higher one gets the
/// opposite), the torques on both nodes, and the energy of bending and twist.
struct Loads {
    force_a: DVec3,
    torque_a: DVec3,
    torque_b: DVec3,
    energy: f64,
}

impl Loads {
    /// A damaged bond's loads: (1 - D) of the elastic ones.
    fn scale(&mut self, keep: f64) {
        self.force_a *= keep;
        self.torque_a *= keep;
        self.torque_b *= keep;
        self.energy *= keep;
    }
}

#[inline(always)]
fn loads(g: &Geometry, en: &Entry, bm: &BeamEntry) -> Loads {
    let e = g.e;
    let m = g.na + g.nb;
    let nh = (m - m.dot(e) * e).normalize();
    let bh = e.cross(nh);
    let [cn1, cn2] = bm.bend_normal;
    let [ct1, ct2] = bm.bend_transverse;
    // phi = e x t in the frame: phi . n^ = -t . b^, phi . b^ = t . n^.
    let (ta_dn, ta_db, tb_dn, tb_db) = (g.ta.dot(nh), g.ta.dot(bh), g.tb.dot(nh), g.tb.dot(bh));
    let (pan, pab, pbn, pbb) = (-ta_db, ta_dn, -tb_db, tb_dn);
    let (man, mbn) = (cn1 * pan + cn2 * pbn, cn2 * pan + cn1 * pbn);
    let (mab, mbb) = (ct1 * pab + ct2 * pbb, ct2 * pab + ct1 * pbb);
    let nanb = g.na.cross(g.nb);
    let psi = nanb.dot(e);
    let twist = bm.torsion * psi;
    // t x n^ and t x b^ = e (t . n^) - n^ (t . e) of both ends: in the torques (a x e is -b^
    // for n^, n^ for b^) and in dU/de.
    let (ta_n, ta_b) = (g.ta.cross(nh), ta_dn * e - g.ca * nh);
    let (tb_n, tb_b) = (g.tb.cross(nh), tb_dn * e - g.cb * nh);
    // n_a x (n_b x e) and n_b x (e x n_a), expanded.
    let (nae, nbe, nab) = (g.na.dot(e), g.nb.dot(e), g.na.dot(g.nb));
    let twist_a = nae * g.nb - nab * e;
    let twist_b = nab * e - nbe * g.na;
    let torque_a = man * ta_b - mab * ta_n - twist * twist_a;
    let torque_b = mbn * tb_b - mbb * tb_n - twist * twist_b;
    let du_de = man * ta_n + mab * ta_b + mbn * tb_n + mbb * tb_b + twist * nanb;
    let bending = (du_de - du_de.dot(e) * e) * g.inv_len;
    let axial = (en.k - en.k_l0 * g.inv_len) * g.d;
    Loads {
        force_a: axial + bending,
        torque_a,
        torque_b,
        energy: 0.5 * (man * pan + mbn * pbn + mab * pab + mbb * pbb + twist * psi),
    }
}

/// Entry k of the table: its forces and torques into the accumulators, its energy, or its
/// breaking.
#[inline(always)]
fn beam_entry<L, const DAMP: bool, const DIAG: bool>(
    inp: &Inputs<L>,
    k: usize,
    acc: &mut Acc,
    half: f64,
) {
    let b = inp.bonds;
    let en = &b.entries[k];
    let bm = &b.beam[k];
    let (me, other) = (en.me as usize, en.other as usize);
    let (lo, hi) = (me.min(other), me.max(other));
    let (x, m) = (inp.nodes.x, inp.m);
    let (xa, xb) = (DVec3::from_array(x[lo]), DVec3::from_array(x[hi]));
    let g = geometry(bm, xa, xb, &m[lo], &m[hi]);
    let mut keep = 1.0 - bm.damage;
    if breaks(&g, bm) {
        let damage = if b.softening > 0.0 {
            bm.damage
                .max(((criterion(&g, bm) - 1.0) / b.softening).min(1.0))
        } else {
            1.0
        };
        if damage >= 1.0 {
            // Reported once: by the lower node's chunk.
            if me == lo {
                let energy = energy_half_step_back(inp, lo, hi, en, bm, half);
                acc.broken.push((b.bond[k], (1.0 - bm.damage) * energy));
            }
            return;
        }
        if damage > bm.damage && me == lo {
            let u = energy_half_step_back(inp, lo, hi, en, bm, half);
            acc.softened
                .push((b.bond[k], damage, (damage - bm.damage) * u));
        }
        keep = 1.0 - damage;
    }
    let mut l = loads(&g, en, bm);
    if keep < 1.0 {
        l.scale(keep);
    }
    let spare = acc.force.len() - 1;
    let (s_me, s_other, inside) = slots(me, other, acc.first, spare);
    let f_me = if me == lo { l.force_a } else { -l.force_a };
    let (t_me, t_other) = if me == lo {
        (l.torque_a, l.torque_b)
    } else {
        (l.torque_b, l.torque_a)
    };
    add(&mut acc.force[s_me], f_me.to_array());
    sub(&mut acc.force[s_other], f_me.to_array());
    add(&mut acc.torque[s_me], t_me.to_array());
    add(&mut acc.torque[s_other], t_other.to_array());
    if DAMP {
        let v = inp.nodes.v;
        let fd = dashpot_force(keep * b.damp[k], g.d.to_array(), v[lo], v[hi], g.inv_len);
        let fd_me = if me == lo { fd } else { fd.map(|c| -c) };
        add(&mut acc.damp[s_me], fd_me);
        sub(&mut acc.damp[s_other], fd_me);
        let td_lo = keep * bm.rotational_damping * (inp.w[hi] - inp.w[lo]);
        let td_me = if me == lo { td_lo } else { -td_lo };
        add(&mut acc.torque_damp[s_me], td_me.to_array());
        sub(&mut acc.torque_damp[s_other], td_me.to_array());
    }
    if DIAG {
        let dl = en.k * g.len - en.k_l0;
        let share = energy_fraction(inside);
        acc.elastic += keep * share * (dl * dl / en.k) + 2.0 * share * l.energy;
    }
}

/// The energy of a breaking bond at the state half a step back (positions x - v h, the
/// orientations turned back by omega h), where the work sums have accounted for its forces.
#[cold]
#[inline(never)]
fn energy_half_step_back<L>(
    inp: &Inputs<L>,
    lo: usize,
    hi: usize,
    en: &Entry,
    bm: &BeamEntry,
    h: f64,
) -> f64 {
    let (x, v) = (inp.nodes.x, inp.nodes.v);
    let back = |i: usize| {
        let xi = DVec3::from_array(x[i]) - h * DVec3::from_array(v[i]);
        let ri = DMat3::from_quat(DQuat::from_scaled_axis(-h * inp.w[i])) * inp.m[i];
        (xi, ri)
    };
    let ((xa, ra), (xb, rb)) = (back(lo), back(hi));
    let g = geometry(bm, xa, xb, &ra, &rb);
    let dl = en.k * g.len - en.k_l0;
    0.5 * dl * dl / en.k + loads(&g, en, bm).energy
}
