//! A spring's elastic energy now, and the least it holds where it breaks (what a fragment must
//! at least have to break it; see `crate::sleep`).

use crate::bond::table::BondTable;
use crate::geometry::voronoi::V3;

/// The elastic energy (1 - D) k (r - l0)^2 / 2 of every intact bond at positions `x`, as
/// (bond, energy).
pub fn elastic_energies(table: &BondTable, x: &[V3]) -> Vec<(u32, f64)> {
    table
        .bond_entries()
        .map(|k| {
            let (en, lim) = (&table.entries[k], &table.limit[k]);
            let (a, b) = (x[en.me as usize], x[en.other as usize]);
            let r = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt();
            let dl = en.k * r - en.k_l0;
            (table.bond[k], (1.0 - lim.damage) * 0.5 * dl * dl / en.k)
        })
        .collect()
}

/// The least elastic energy of every intact bond on its breaking surface: k (l0 eps_th)^2 / 2,
/// the stretch to its threshold (compression never breaks it), as (bond, energy).
pub fn breaking_energies(table: &BondTable) -> Vec<(u32, f64)> {
    table
        .bond_entries()
        .map(|k| {
            let (en, lim) = (&table.entries[k], &table.limit[k]);
            let stretch = lim.rest_length / lim.inv_strain_threshold;
            (table.bond[k], 0.5 * en.k * stretch * stretch)
        })
        .collect()
}
