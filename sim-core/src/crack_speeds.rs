//! Crack-tip speeds, read from the log of broken bonds on the reference sphere.
//!
//! A break extends the crack at the tip it touches: its predecessor is the latest earlier break
//! on one of its two triangles (for a break of an advancing tip, the one before it on the
//! path). Walking back along predecessors until the path's start lies at least a window W away
//! (W = [`WINDOW_BONDS`] mean bond lengths, along the sphere between bond midpoints) gives the
//! tip's displacement d over the time it took, t_k - t_start: the break's tip speed d / (t_k -
//! t_start). Lengths below the window would be lattice noise (a midpoint moves by half a bond
//! in a zigzag); a path shorter than it, a nucleation, a walk of more than [`MAX_WALK`] breaks
//! that stays within W (damage filling an area, not a tip) and a path broken within one
//! instant (breaks of one step are not a travelling tip) have no speed. A tip that waited
//! before it ran counts its wait for the first W of the run.

use crate::cracks::BrokenBond;
use crate::geometry::Mesh;

/// The window, in mean bond lengths.
pub const WINDOW_BONDS: f64 = 4.0;
/// The longest walk back along predecessors.
pub const MAX_WALK: usize = 64;

/// Per break of `log` (in order of breaking), its tip speed (m/s), or `None` (see the module
/// doc).
pub fn tip_speeds(mesh: &Mesh, log: &[BrokenBond]) -> Vec<Option<f64>> {
    let position: Vec<[f64; 3]> = log.iter().map(|b| midpoint(mesh, b.bond)).collect();
    let window = WINDOW_BONDS * mesh.mean_bond_length();
    let mut last_on_triangle = vec![u32::MAX; mesh.triangles.len()];
    let mut predecessor = vec![u32::MAX; log.len()];
    for (k, b) in log.iter().enumerate() {
        for &t in &mesh.bond_triangles[b.bond as usize] {
            let seen = last_on_triangle[t as usize];
            if seen != u32::MAX && (predecessor[k] == u32::MAX || seen > predecessor[k]) {
                predecessor[k] = seen;
            }
            last_on_triangle[t as usize] = k as u32;
        }
    }
    let arc = |a: [f64; 3], b: [f64; 3]| {
        let chord = (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>().sqrt();
        2.0 * mesh.radius * (0.5 * chord / mesh.radius).min(1.0).asin()
    };
    (0..log.len())
        .map(|k| {
            let mut start = k;
            for _ in 0..MAX_WALK {
                start = match predecessor[start] {
                    u32::MAX => return None,
                    p => p as usize,
                };
                let d = arc(position[k], position[start]);
                if d >= window {
                    let dt = log[k].time - log[start].time;
                    return (dt > 0.0).then(|| d / dt);
                }
            }
            None
        })
        .collect()
}

/// Bond `b`'s midpoint, projected onto the sphere of the mesh's radius.
pub fn midpoint(mesh: &Mesh, b: u32) -> [f64; 3] {
    let [i, j] = mesh.bonds[b as usize];
    let (p, q) = (mesh.positions[i as usize], mesh.positions[j as usize]);
    let m = [0, 1, 2].map(|c| 0.5 * (p[c] + q[c]));
    let r = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
    m.map(|c| c * mesh.radius / r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cracks::tests::broken;
    use crate::geometry::Placement;
    use crate::speed_stats::quantile;

    /// Breaking the bonds that cross one meridian half, from the north pole south, one bond per
    /// unit of time: a single tip whose speed is its advance per time, about the bonds'
    /// spacing along the path; the same breaks all at one time have no speed, and neither has
    /// the start of the path, within the window.
    #[test]
    fn a_tip_running_at_a_known_pace() {
        let mesh = Mesh::generate(3000, 1.0, Placement::PoissonDisk, 0.5, 2).unwrap();
        let p = |i: u32| mesh.positions[i as usize];
        // Bonds crossing the half-plane y = 0, x > 0, ordered by their midpoint's height.
        let mut cut: Vec<(f64, u32)> = (0..mesh.bonds.len() as u32)
            .filter_map(|b| {
                let [i, j] = mesh.bonds[b as usize];
                let (a, c) = (p(i), p(j));
                let crosses = (a[1] > 0.0) != (c[1] > 0.0) && a[0] + c[0] > 0.0;
                crosses.then(|| (-(a[2] + c[2]), b))
            })
            .collect();
        cut.sort_by(|a, b| a.0.total_cmp(&b.0));
        let bonds: Vec<u32> = cut.iter().map(|c| c.1).collect();
        let log = broken(&bonds);
        let pos: Vec<[f64; 3]> = bonds.iter().map(|&b| midpoint(&mesh, b)).collect();
        let speeds = tip_speeds(&mesh, &log);
        let window = WINDOW_BONDS * mesh.mean_bond_length();
        // The path runs half a circle (length pi) in bonds.len() breaks.
        let pace = std::f64::consts::PI / bonds.len() as f64;
        let measured: Vec<f64> = speeds.iter().flatten().copied().collect();
        assert!(measured.len() > bonds.len() * 3 / 4, "{}", measured.len());
        for (k, s) in speeds.iter().enumerate() {
            let travelled = (0..3).map(|c| (pos[k][c] - pos[0][c]).powi(2)).sum::<f64>();
            if travelled.sqrt() < 0.8 * window {
                assert_eq!(*s, None, "break {k} within the window");
            }
        }
        let mut sorted = measured.clone();
        sorted.sort_by(f64::total_cmp);
        let median = quantile(&sorted, 0.5);
        assert!((median / pace - 1.0).abs() < 0.2, "{median} against {pace}");

        let at_once: Vec<BrokenBond> = log.iter().map(|b| BrokenBond { time: 0.0, ..*b }).collect();
        assert!(tip_speeds(&mesh, &at_once).iter().all(Option::is_none));
    }
}
