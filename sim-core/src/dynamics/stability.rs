//! The stable time step of the spring network.
//!
//! Velocity Verlet is stable for dt < 2 / omega_max, omega_max^2 the largest eigenvalue of
//! M^-1 K. We bound it from above with the block Gershgorin theorem on M^-1/2 K M^-1/2:
//! omega_max^2 <= max_i [ lambda_max(K_ii) / m_i + sum_j k_ij / sqrt(m_i m_j) ], where
//! K_ii = sum_j k_ij e_ij e_ij^T is the node's 3x3 stiffness block and every off-diagonal block
//! k_ij e e^T has norm k_ij. The bound is rigorous, so `dt_fraction = 1` is still stable; for a
//! regular triangular network it over-estimates omega_max by about 20 %.
//! With bond dashpots of damping ratio zeta the limit shrinks by sqrt(1 + zeta^2) - zeta.

use crate::geometry::voronoi::V3;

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
