//! The formulas of one beam (see [`super`] for the model), written once over
//! [`Real`] so that the kernel runs them on one bond (`f64`) or on four (`F4`) with the same
//! operations in the same order.

use super::row::BeamEntry;
use crate::bond::simd::{Real, M, V};
use crate::bond::table::Entry;

/// A beam's constants, lane by lane.
#[derive(Clone, Copy)]
pub struct Params<R> {
    pub axis: V<R>,
    pub normal: V<R>,
    pub cn1: R,
    pub cn2: R,
    pub ct1: R,
    pub ct2: R,
    pub torsion: R,
    pub k: R,
    pub k_l0: R,
    pub rest_length: R,
    pub inv_strain_threshold: R,
    pub inv_bending_threshold: R,
}

impl Params<f64> {
    #[inline(always)]
    pub fn of(en: &Entry, bm: &BeamEntry) -> Params<f64> {
        Params {
            axis: V::from_array(bm.axis),
            normal: V::from_array(bm.normal),
            cn1: bm.bend_normal[0],
            cn2: bm.bend_normal[1],
            ct1: bm.bend_transverse[0],
            ct2: bm.bend_transverse[1],
            torsion: bm.torsion,
            k: en.k,
            k_l0: en.k_l0,
            rest_length: bm.rest_length,
            inv_strain_threshold: bm.inv_strain_threshold,
            inv_bending_threshold: bm.inv_bending_threshold,
        }
    }
}

/// A bond's state in its lower -> higher frame.
#[derive(Clone, Copy)]
pub struct Geometry<R> {
    /// Chord x_b - x_a, its length and its inverse, and its direction.
    pub d: V<R>,
    pub len: R,
    pub inv_len: R,
    pub e: V<R>,
    /// The rest direction and normal as each node has turned them.
    pub ta: V<R>,
    pub tb: V<R>,
    pub na: V<R>,
    pub nb: V<R>,
    /// e . t of both ends: |phi|^2 = |e x t|^2 = 1 - (e . t)^2.
    pub ca: R,
    pub cb: R,
}

#[inline(always)]
pub fn geometry<R: Real>(p: &Params<R>, xa: V<R>, xb: V<R>, ra: &M<R>, rb: &M<R>) -> Geometry<R> {
    let d = xb - xa;
    let len = d.length_squared().sqrt();
    let inv_len = R::splat(1.0) / len;
    let e = d.scale(inv_len);
    let (ta, tb) = (ra.apply(p.axis), rb.apply(p.axis));
    Geometry {
        d,
        len,
        inv_len,
        e,
        ta,
        tb,
        na: ra.apply(p.normal),
        nb: rb.apply(p.normal),
        ca: e.dot(ta),
        cb: e.dot(tb),
    }
}

/// The breaking rule's two parts: the squared strain term (eps / eps_th)^2 and the larger
/// squared bending rotation max |phi|^2 of the two ends.
#[inline(always)]
pub fn rule_parts<R: Real>(g: &Geometry<R>, p: &Params<R>) -> (R, R) {
    let one = R::splat(1.0);
    let strain = (g.len / p.rest_length - one).max0() * p.inv_strain_threshold;
    let bend_a = g.ca.neg_mul_add(g.ca, one);
    let bend_b = g.cb.neg_mul_add(g.cb, one);
    (strain * strain, bend_a.max(bend_b))
}

/// Whether (eps / eps_th)^2 + max |phi| / theta_th >= 1, without a square root.
#[inline(always)]
pub fn breaks(strain2: f64, bend2: f64, inv_theta: f64) -> bool {
    let room = 1.0 - strain2;
    room <= 0.0 || bend2 * inv_theta * inv_theta >= room * room
}

/// The breaking rule's left-hand side (the softening law's measure).
#[inline(always)]
pub fn criterion(strain2: f64, bend2: f64, inv_theta: f64) -> f64 {
    strain2 + bend2.max(0.0).sqrt() * inv_theta
}

/// The elastic loads of a bond: the force on its lower node (the higher one gets the
/// opposite), the torques on both nodes, and the energy of bending and twist.
#[derive(Clone, Copy)]
pub struct Loads<R> {
    pub force_a: V<R>,
    pub torque_a: V<R>,
    pub torque_b: V<R>,
    pub energy: R,
}

impl Loads<f64> {
    /// A damaged bond's loads: (1 - D) of the elastic ones.
    pub fn scale(&mut self, keep: f64) {
        self.force_a = self.force_a.scale(keep);
        self.torque_a = self.torque_a.scale(keep);
        self.torque_b = self.torque_b.scale(keep);
        self.energy *= keep;
    }
}

#[inline(always)]
pub fn loads<R: Real>(g: &Geometry<R>, p: &Params<R>) -> Loads<R> {
    let e = g.e;
    let m = g.na + g.nb;
    let mp = e.neg_mul_add(m.dot(e), m);
    let nh = mp.scale(R::splat(1.0) / mp.length_squared().sqrt());
    let bh = e.cross(nh);
    // phi = e x t in the frame: phi . n^ = -t . b^, phi . b^ = t . n^.
    let (ta_dn, ta_db, tb_dn, tb_db) = (g.ta.dot(nh), g.ta.dot(bh), g.tb.dot(nh), g.tb.dot(bh));
    let (pan, pab, pbn, pbb) = (-ta_db, ta_dn, -tb_db, tb_dn);
    let (man, mbn) = (
        p.cn2.mul_add(pbn, p.cn1 * pan),
        p.cn1.mul_add(pbn, p.cn2 * pan),
    );
    let (mab, mbb) = (
        p.ct2.mul_add(pbb, p.ct1 * pab),
        p.ct1.mul_add(pbb, p.ct2 * pab),
    );
    let nanb = g.na.cross(g.nb);
    let psi = nanb.dot(e);
    let twist = p.torsion * psi;
    // t x n^ and t x b^ = e (t . n^) - n^ (t . e) of both ends: in the torques (a x e is -b^
    // for n^, n^ for b^) and in dU/de.
    let (ta_n, ta_b) = (g.ta.cross(nh), e.mul_sub(ta_dn, nh.scale(g.ca)));
    let (tb_n, tb_b) = (g.tb.cross(nh), e.mul_sub(tb_dn, nh.scale(g.cb)));
    // n_a x (n_b x e) and n_b x (e x n_a), expanded.
    let (nae, nbe, nab) = (g.na.dot(e), g.nb.dot(e), g.na.dot(g.nb));
    let twist_a = g.nb.mul_sub(nae, e.scale(nab));
    let twist_b = e.mul_sub(nab, g.na.scale(nbe));
    let torque_a = twist_a.neg_mul_add(twist, ta_n.neg_mul_add(mab, ta_b.scale(man)));
    let torque_b = twist_b.neg_mul_add(twist, tb_n.neg_mul_add(mbb, tb_b.scale(mbn)));
    let du_de = nanb.mul_add(
        twist,
        tb_b.mul_add(mbb, tb_n.mul_add(mbn, ta_b.mul_add(mab, ta_n.scale(man)))),
    );
    let bending = e.neg_mul_add(du_de.dot(e), du_de).scale(g.inv_len);
    let axial = g.d.scale(p.k_l0.neg_mul_add(g.inv_len, p.k));
    let half = R::splat(0.5);
    Loads {
        force_a: axial + bending,
        torque_a,
        torque_b,
        energy: half
            * twist.mul_add(
                psi,
                mbb.mul_add(pbb, mab.mul_add(pab, mbn.mul_add(pbn, man * pan))),
            ),
    }
}

/// The axial energy k (L - l0)^2 / 2 as the spring kernel books it, dl^2 / k with
/// dl = k L - k l0.
#[inline(always)]
pub fn axial_energy2<R: Real>(g: &Geometry<R>, p: &Params<R>) -> R {
    let dl = p.k.mul_sub(g.len, p.k_l0);
    dl * dl / p.k
}
