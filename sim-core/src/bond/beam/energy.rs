//! A beam's elastic energy now, and the least it holds anywhere on its breaking surface (what a
//! fragment must at least have to break it; see `crate::sleep`).
//!
//! On the surface (eps / eps_th)^2 + |phi| / theta_th = 1 (|phi| the larger end's bending
//! rotation, eps counted in tension), write u = (eps / eps_th)^2 in [0, 1]: the stretch holds
//! S u with S = k (l0 eps_th)^2 / 2, and the cheapest bending to |phi| = theta_th (1 - u) holds
//! B (1 - u)^2. B: with the other end free, the energy (c1 p^2 + 2 c2 p q + c1 q^2) / 2 of one
//! axis is least at q = -c2 p / c1, (c1 - c2^2 / c1) p^2 / 2, and the cheaper of the two axes
//! takes all of |phi|: B = min over the axes of (c1 - c2^2 / c1) theta_th^2 / 2 (torsion adds
//! only). The minimum of S u + B (1 - u)^2 is S - S^2 / (4 B) at 1 - u = S / (2 B) when
//! S < 2 B, and B (pure bending) otherwise. It lies below both S and B where they are close
//! (3/4 of either at S = B): the smaller of the two pure modes is not a safe bound.

use super::formulas::{axial_energy2, geometry, loads, Params};
use super::row::BeamEntry;
use crate::bond::simd::{M, V};
use crate::bond::table::BondTable;
use crate::geometry::voronoi::V3;
use glam::DMat3;

/// The elastic energy of every intact bond at positions `x` and node rotations `rot`, with the
/// kernel's formulas, as (bond, energy).
pub fn elastic_energies(table: &BondTable<BeamEntry>, x: &[V3], rot: &[DMat3]) -> Vec<(u32, f64)> {
    table
        .bond_entries()
        .map(|k| {
            let (en, bm) = (&table.entries[k], &table.rows[k]);
            let (a, b) = (en.me as usize, en.other as usize);
            let p = Params::of(en, bm);
            let frame = |i: usize| M::from_cols_array(&rot[i].to_cols_array());
            let g = geometry(
                &p,
                V::from_array(x[a]),
                V::from_array(x[b]),
                &frame(a),
                &frame(b),
            );
            let energy = 0.5 * axial_energy2(&g, &p) + loads(&g, &p).energy;
            (table.bond[k], (1.0 - bm.damage) * energy)
        })
        .collect()
}

/// The least elastic energy of every intact bond on its breaking surface (module doc), as
/// (bond, energy).
pub fn breaking_energies(table: &BondTable<BeamEntry>) -> Vec<(u32, f64)> {
    table
        .bond_entries()
        .map(|k| {
            let (en, bm) = (&table.entries[k], &table.rows[k]);
            let stretch = bm.rest_length / bm.inv_strain_threshold;
            let theta = 1.0 / bm.inv_bending_threshold;
            let stiffness = |[c1, c2]: [f64; 2]| c1 - c2 * c2 / c1;
            let bend = stiffness(bm.bend_normal).min(stiffness(bm.bend_transverse));
            (
                table.bond[k],
                least_breaking_energy(0.5 * en.k * stretch * stretch, 0.5 * bend * theta * theta),
            )
        })
        .collect()
}

/// min over u in [0, 1] of s u + b (1 - u)^2: the least energy on the breaking surface of a
/// bond whose pure stretch to break holds `s` and whose pure bending to break holds `b`.
pub fn least_breaking_energy(s: f64, b: f64) -> f64 {
    if s < 2.0 * b {
        s - s * s / (4.0 * b)
    } else {
        b
    }
}

#[cfg(test)]
mod tests {
    use super::least_breaking_energy;

    #[test]
    fn the_least_breaking_energy_is_the_minimum_over_the_surface() {
        for (s, b) in [(1.0, 1.0), (0.3, 2.0), (5.0, 1.0), (2.0, 1.0), (1e-6, 3.0)] {
            // A fine scan of the surface, and the closed form is its minimum.
            let scan = (0..=100_000)
                .map(|i| i as f64 / 100_000.0)
                .map(|u| s * u + b * (1.0 - u) * (1.0 - u))
                .fold(f64::INFINITY, f64::min);
            let exact = least_breaking_energy(s, b);
            assert!(
                exact <= scan + 1e-12 && scan - exact < 1e-9 * (s + b),
                "{s} {b}: {exact} vs {scan}"
            );
            assert!(exact <= s.min(b) + 1e-15);
        }
        // Where the two modes cost the same, the mix costs a quarter less.
        assert!((least_breaking_energy(1.0, 1.0) - 0.75).abs() < 1e-15);
    }
}
