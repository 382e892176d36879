//! The stable time step of the spring network.
//!
//! Velocity Verlet is stable for dt < 2 / omega_max, omega_max^2 the largest eigenvalue of
//! M^-1 K. We bound it from above with the block Gershgorin theorem on M^-1/2 K M^-1/2:
//! omega_max^2 <= max_i [ lambda_max(K_ii) / m_i + sum_j k_ij / sqrt(m_i m_j) ], where
//! K_ii = sum_j k_ij e_ij e_ij^T is the node's 3x3 stiffness block and every off-diagonal block
//! k_ij e e^T has norm k_ij. The bound is rigorous, so `dt_fraction = 1` is still stable; for a
//! regular triangular network it over-estimates omega_max by about 20 %.
//! With bond dashpots of damping ratio zeta the limit shrinks by sqrt(1 + zeta^2) - zeta.

use crate::bond::beam::sections::BeamSections;
use crate::geometry::voronoi::V3;
use glam::DVec3;

/// Largest eigenvalue of a symmetric 3x3 matrix (trigonometric closed form).
pub fn sym3_max_eigenvalue(m: [[f64; 3]; 3]) -> f64 {
    let p1 = m[0][1].powi(2) + m[0][2].powi(2) + m[1][2].powi(2);
    let q = (m[0][0] + m[1][1] + m[2][2]) / 3.0;
    if p1 <= 1e-30 * q.abs().max(1e-300) {
        return m[0][0].max(m[1][1]).max(m[2][2]);
    }
    let p2 = (m[0][0] - q).powi(2) + (m[1][1] - q).powi(2) + (m[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = |i: usize, j: usize| (m[i][j] - if i == j { q } else { 0.0 }) / p;
    let det = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1))
        - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0))
        + b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
    let r = (det / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    q + 2.0 * p * phi.cos()
}

/// Upper bound of omega_max (rad/s) for bonds with stiffness `k` between nodes of mass `mass`.
pub fn omega_max_bound(positions: &[V3], mass: &[f64], bonds: &[[u32; 2]], k: &[f64]) -> f64 {
    let n = positions.len();
    let mut block = vec![[[0.0f64; 3]; 3]; n];
    let mut off = vec![0.0f64; n];
    for (b, &[i, j]) in bonds.iter().enumerate() {
        let (i, j) = (i as usize, j as usize);
        let d = [
            positions[j][0] - positions[i][0],
            positions[j][1] - positions[i][1],
            positions[j][2] - positions[i][2],
        ];
        let l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        for r in 0..3 {
            for c in 0..3 {
                let v = k[b] * d[r] * d[c] / l2;
                block[i][r][c] += v;
                block[j][r][c] += v;
            }
        }
        let s = k[b] / (mass[i] * mass[j]).sqrt();
        off[i] += s;
        off[j] += s;
    }
    (0..n)
        .map(|i| sym3_max_eigenvalue(block[i]) / mass[i] + off[i])
        .fold(0.0f64, f64::max)
        .sqrt()
}

/// The same bound for a beam network, whose nodes also rotate: block Gershgorin over each
/// node's 6 x 6 block (translation and rotation together) of D^-1/2 K D^-1/2, D = diag(m, m,
/// m, I, I, I): omega_max^2 <= max_i [lambda_max(S_ii) + sum_j ||S_ij||_2], with the Timoshenko
/// element stiffness of every bond (module doc of [`crate::bond::beam::sections`]). Keeping a node's
/// translation-rotation coupling inside its diagonal block, where its eigenvalue counts
/// instead of its norm, makes the bound about half as loose as 3 x 3 blocks.
pub fn omega_max_bound_beams(
    bonds: &[[u32; 2]],
    mass: &[f64],
    axial: &[f64],
    rest_length: &[f64],
    beams: &BeamSections,
) -> f64 {
    use nalgebra::{Matrix3, Matrix6, SymmetricEigen};
    let n = mass.len();
    let inertia = &beams.inertia;
    let mut diag = vec![Matrix6::<f64>::zeros(); n];
    let mut off = vec![0.0f64; n];
    let scale = |i: usize| {
        [
            mass[i], mass[i], mass[i], inertia[i], inertia[i], inertia[i],
        ]
    };
    for (b, &[i, j]) in bonds.iter().enumerate() {
        let (i, j) = (i as usize, j as usize);
        let e = beams.axis[b];
        let nrm = beams.normal[b];
        let q = Matrix3::from_columns(&[to_na(e), to_na(e.cross(nrm)), to_na(nrm)]);
        let (kii, kij, kjj) = element_blocks(b, axial, rest_length, beams);
        // Local -> world: every 3 x 3 sub-block turns with the bond frame.
        let world = |k: &Matrix6<f64>| {
            let mut w = Matrix6::zeros();
            for (r, c) in [(0, 0), (0, 3), (3, 0), (3, 3)] {
                let sub: Matrix3<f64> = k.fixed_view::<3, 3>(r, c).into_owned();
                w.fixed_view_mut::<3, 3>(r, c)
                    .copy_from(&(q * sub * q.transpose()));
            }
            w
        };
        let scaled = |k: &Matrix6<f64>, a: usize, c: usize| {
            let (sa, sc) = (scale(a), scale(c));
            Matrix6::from_fn(|r, col| k[(r, col)] / (sa[r] * sc[col]).sqrt())
        };
        diag[i] += scaled(&world(&kii), i, i);
        diag[j] += scaled(&world(&kjj), j, j);
        // The 2-norm does not change under the rotation: take it in the local frame.
        let s = scaled(&kij, i, j);
        let norm = SymmetricEigen::new(s.transpose() * s)
            .eigenvalues
            .max()
            .max(0.0)
            .sqrt();
        off[i] += norm;
        off[j] += norm;
    }
    (0..n)
        .map(|i| SymmetricEigen::new(diag[i]).eigenvalues.max() + off[i])
        .fold(0.0f64, f64::max)
        .sqrt()
}

fn to_na(v: DVec3) -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::new(v.x, v.y, v.z)
}

/// The Timoshenko element's 6 x 6 blocks (K_ii, K_ij, K_jj) of bond b in its local frame:
/// x along the bond, y = e x n in the plane, z = n the normal; dofs (u_x, u_y, u_z, theta_x,
/// theta_y, theta_z). Bending about z (coefficients `bend_normal`) couples u_y with theta_z,
/// bending about y (`bend_transverse`) couples u_z with theta_y.
fn element_blocks(
    b: usize,
    axial: &[f64],
    rest_length: &[f64],
    beams: &BeamSections,
) -> (
    nalgebra::Matrix6<f64>,
    nalgebra::Matrix6<f64>,
    nalgebra::Matrix6<f64>,
) {
    use nalgebra::Matrix6;
    let l = rest_length[b];
    let [cn1, cn2] = beams.bend_normal[b];
    let [ct1, ct2] = beams.bend_transverse[b];
    let (sn, st) = (cn1 + cn2, ct1 + ct2);
    let (ka, kt) = (axial[b], beams.torsion[b]);
    let (mut kii, mut kij) = (Matrix6::<f64>::zeros(), Matrix6::<f64>::zeros());
    for (r, c, ii, ij) in [
        (0, 0, ka, -ka),
        (1, 1, 2.0 * sn / (l * l), -2.0 * sn / (l * l)),
        (2, 2, 2.0 * st / (l * l), -2.0 * st / (l * l)),
        (3, 3, kt, -kt),
        (4, 4, ct1, ct2),
        (5, 5, cn1, cn2),
    ] {
        kii[(r, c)] = ii;
        kij[(r, c)] = ij;
    }
    // Translation-rotation coupling.
    for (r, c, v) in [(1, 5, sn / l), (2, 4, -st / l)] {
        kii[(r, c)] = v;
        kii[(c, r)] = v;
        kij[(r, c)] = v;
        kij[(c, r)] = -v;
    }
    let mut kjj = kii;
    for (r, c) in [(1, 5), (5, 1), (2, 4), (4, 2)] {
        kjj[(r, c)] = -kii[(r, c)];
    }
    (kii, kij, kjj)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalue_of_known_matrices() {
        assert!(
            (sym3_max_eigenvalue([[2.0, 0.0, 0.0], [0.0, 5.0, 0.0], [0.0, 0.0, 1.0]]) - 5.0).abs()
                < 1e-12
        );
        // [[2,1,0],[1,2,0],[0,0,1]] has eigenvalues 3, 1, 1.
        assert!(
            (sym3_max_eigenvalue([[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 1.0]]) - 3.0).abs()
                < 1e-12
        );
    }

    #[test]
    fn two_masses_bound_is_exact() {
        // One spring between two equal masses: omega^2 = 2k/m exactly, and the bound is
        // k/m + k/m = 2k/m.
        let w = omega_max_bound(&[[0.0; 3], [1.0, 0.0, 0.0]], &[2.0, 2.0], &[[0, 1]], &[8.0]);
        assert!((w - (2.0f64 * 8.0 / 2.0).sqrt()).abs() < 1e-12);
    }
}
