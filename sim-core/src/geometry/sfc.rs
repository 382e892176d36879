//! Space-filling-curve ordering of points on the sphere.
//!
//! Nodes are renumbered along a 3D Hilbert curve so that nodes close on the sphere are close in
//! memory: the force loop then reads neighbour positions from cache instead of RAM (random
//! order costs about 2x at 10^5 nodes).

/// Bits per axis of the Hilbert key (3 x 21 = 63 bits fit a u64).
const BITS: u32 = 21;

/// Hilbert index of a point with coordinates in [-1, 1]^3 (Skilling's transpose algorithm).
pub fn hilbert_key(p: [f64; 3]) -> u64 {
    let scale = ((1u64 << BITS) - 1) as f64;
    let mut x = [0u32; 3];
    for k in 0..3 {
        let u = ((p[k] + 1.0) * 0.5).clamp(0.0, 1.0);
        x[k] = (u * scale) as u32;
    }
    // Inverse undo of the excess work (axes -> transpose).
    let m = 1u32 << (BITS - 1);
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    // Gray encode.
    for i in 1..3 {
        x[i] ^= x[i - 1];
    }
    let mut t = 0;
    let mut q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for xi in x.iter_mut() {
        *xi ^= t;
    }
    // Interleave the transposed bits, most significant first.
    let mut key = 0u64;
    for b in (0..BITS).rev() {
        for xi in x.iter() {
            key = (key << 1) | u64::from((xi >> b) & 1);
        }
    }
    key
}

/// Sorts points (on a sphere of radius `radius`) along the Hilbert curve, in place.
pub fn sort_along_curve(points: &mut [[f64; 3]], radius: f64) {
    let inv = 1.0 / radius;
    points.sort_by_cached_key(|p| hilbert_key([p[0] * inv, p[1] * inv, p[2] * inv]));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_a_bijection_on_a_small_grid() {
        // On a 4x4x4 grid of cell centres the keys of distinct cells must be distinct.
        let mut keys = std::collections::HashSet::new();
        let n = 4;
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let c = |v: usize| -1.0 + (2.0 * v as f64 + 1.0) / n as f64;
                    keys.insert(hilbert_key([c(i), c(j), c(k)]));
                }
            }
        }
        assert_eq!(keys.len(), n * n * n);
    }

    #[test]
    fn consecutive_cells_are_adjacent() {
        // The defining property of a Hilbert curve: consecutive cells share a face.
        let n = 8usize;
        let c = |v: usize| -1.0 + (2.0 * v as f64 + 1.0) / n as f64;
        let mut cells: Vec<(u64, [usize; 3])> = Vec::new();
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    cells.push((hilbert_key([c(i), c(j), c(k)]), [i, j, k]));
                }
            }
        }
        cells.sort();
        for w in cells.windows(2) {
            let d: usize = (0..3).map(|a| w[0].1[a].abs_diff(w[1].1[a])).sum();
            assert_eq!(
                d, 1,
                "cells {:?} and {:?} are not neighbours",
                w[0].1, w[1].1
            );
        }
    }
}
