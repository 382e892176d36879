//! The beams' section properties: each bond is an elastic Timoshenko beam of length l, width
//! w (the bond's cross-section width, in the shell's plane) and height h (the thickness); each
//! node is a rigid disk with an orientation.
//!
//! About an axis a perpendicular to the bond, with I_a its second moment of area and
//! Phi_a = 12 E I_a / (kappa G A l^2) the shear correction (kappa = 5/6, G = E / (2 (1 + nu))),
//! the end moments of a beam whose ends are turned by phi_i and phi_j against its chord are
//!   M_i = c1 phi_i + c2 phi_j,  M_j = c2 phi_i + c1 phi_j,
//!   c1 = (4 + Phi_a) E I_a / (l (1 + Phi_a)),  c2 = (2 - Phi_a) E I_a / (l (1 + Phi_a)),
//! and the energy is (c1 phi_i^2 + 2 c2 phi_i phi_j + c1 phi_j^2) / 2 (Euler-Bernoulli for
//! Phi = 0: 4 E I / l and 2 E I / l). Two axes: the shell normal n (in-plane bending,
//! I_n = h w^3 / 12) and b = e x n in the plane (out-of-plane bending, I_b = w h^3 / 12).
//! Torsion about the bond: G J / l with J of a w x h rectangle (Saint-Venant).
//!
//! A node's moment of inertia is that of its Voronoi cell as a disk of area A_i and height h
//! about an axis in its plane, I_i = m_i (A_i / (4 pi) + h^2 / 12), taken the same about every
//! axis (an isotropic inertia keeps the rotational equation of motion free of gyroscopic terms;
//! the spin about the normal gets half of a disk's true inertia, documented in docs/model.md).

use crate::config::RunConfig;
use crate::geometry::Mesh;
use glam::DVec3;

/// Shear correction factor of a rectangular section.
const KAPPA: f64 = 5.0 / 6.0;

/// Per-bond beam coefficients and per-node inertia.
#[derive(Clone, Debug)]
pub struct BeamSections {
    /// (c1, c2) about the normal (in-plane bending) per bond (N m).
    pub bend_normal: Vec<[f64; 2]>,
    /// (c1, c2) about the in-plane transverse axis (out-of-plane bending) per bond (N m).
    pub bend_transverse: Vec<[f64; 2]>,
    /// Torsion stiffness G J / l per bond (N m).
    pub torsion: Vec<f64>,
    /// Unit bond direction from the lower to the higher node at rest.
    pub axis: Vec<DVec3>,
    /// Unit shell normal at the bond at rest, perpendicular to `axis`.
    pub normal: Vec<DVec3>,
    /// Dashpot on the relative angular velocity of the two nodes (N m s).
    pub rotational_damping: Vec<f64>,
    /// Moment of inertia of each node (kg m^2) and its inverse.
    pub inertia: Vec<f64>,
    pub inv_inertia: Vec<f64>,
}

/// Torsion constant of a rectangle with sides `w` and `h` (Saint-Venant's approximation,
/// within 4 % for any aspect ratio): J = a b^3 (1/3 - 0.21 (b/a) (1 - b^4 / (12 a^4))),
/// a >= b.
pub fn torsion_constant(w: f64, h: f64) -> f64 {
    let (a, b) = (w.max(h), w.min(h));
    let r = b / a;
    a * b.powi(3) * (1.0 / 3.0 - 0.21 * r * (1.0 - r.powi(4) / 12.0))
}

/// (c1, c2) of the bending about an axis with second moment `i_a`, for a beam of length `l`
/// and area `area` (see the module doc).
pub fn bending_coefficients(young: f64, shear: f64, i_a: f64, area: f64, l: f64) -> [f64; 2] {
    let phi = 12.0 * young * i_a / (KAPPA * shear * area * l * l);
    let k = young * i_a / (l * (1.0 + phi));
    [(4.0 + phi) * k, (2.0 - phi) * k]
}

impl BeamSections {
    pub fn new(
        mesh: &Mesh,
        cfg: &RunConfig,
        mass: &[f64],
        rest_length: &[f64],
        width: &[f64],
    ) -> BeamSections {
        let (e, h) = (cfg.young, cfg.thickness);
        let g = e / (2.0 * (1.0 + cfg.poisson_ratio));
        let inertia: Vec<f64> = mass
            .iter()
            .zip(&mesh.cell_areas)
            .map(|(m, a)| m * (a / (4.0 * std::f64::consts::PI) + h * h / 12.0))
            .collect();
        let nb = mesh.bonds.len();
        let mut s = BeamSections {
            bend_normal: Vec::with_capacity(nb),
            bend_transverse: Vec::with_capacity(nb),
            torsion: Vec::with_capacity(nb),
            axis: Vec::with_capacity(nb),
            normal: Vec::with_capacity(nb),
            rotational_damping: Vec::with_capacity(nb),
            inv_inertia: inertia.iter().map(|i| 1.0 / i).collect(),
            inertia,
        };
        for (b, &[i, j]) in mesh.bonds.iter().enumerate() {
            let (pi, pj) = (
                DVec3::from_array(mesh.positions[i as usize]),
                DVec3::from_array(mesh.positions[j as usize]),
            );
            let axis = (pj - pi).normalize();
            let mid = 0.5 * (pi + pj);
            let normal = (mid - mid.dot(axis) * axis).normalize();
            let (l, w) = (rest_length[b], width[b]);
            let area = w * h;
            let bn = bending_coefficients(e, g, h * w.powi(3) / 12.0, area, l);
            let bt = bending_coefficients(e, g, w * h.powi(3) / 12.0, area, l);
            let kt = g * torsion_constant(w, h) / l;
            let (ii, ij) = (s.inertia[i as usize], s.inertia[j as usize]);
            let k_rot = bn[0].max(bt[0]).max(kt);
            s.rotational_damping
                .push(cfg.rotational_damping * 2.0 * (k_rot * ii * ij / (ii + ij)).sqrt());
            s.bend_normal.push(bn);
            s.bend_transverse.push(bt);
            s.torsion.push(kt);
            s.axis.push(axis);
            s.normal.push(normal);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torsion_constant_limits() {
        // A thin strip: a b^3 / 3 to within a few per cent; a square: 0.1406 a^4.
        let strip = torsion_constant(100.0, 1.0);
        assert!((strip / (100.0 / 3.0) - 1.0).abs() < 0.01, "{strip}");
        let square = torsion_constant(1.0, 1.0);
        assert!((square - 0.1406).abs() < 0.003, "{square}");
    }

    #[test]
    fn slender_beams_have_euler_bernoulli_coefficients() {
        // Phi -> 0: c1 = 4 E I / l, c2 = 2 E I / l.
        let [c1, c2] = bending_coefficients(1.0, 0.4, 1e-12, 1e-4, 1.0);
        assert!((c1 / 4e-12 - 1.0).abs() < 1e-6 && (c2 / 2e-12 - 1.0).abs() < 1e-6);
        // A deep beam is softer in bending: c1 + c2 = 6 E I / (l (1 + Phi)).
        let [d1, d2] = bending_coefficients(1.0, 0.4, 1.0 / 12.0, 1.0, 1.0);
        let phi = 12.0 / 12.0 / (KAPPA * 0.4);
        assert!(((d1 + d2) / (6.0 / 12.0 / (1.0 + phi)) - 1.0).abs() < 1e-12);
    }
}
