//! Fragments: connected components of nodes over intact bonds.
//!
//! A fragment's id is the smallest node index in it, so ids are stable over time and a split
//! keeps one child's id. Labelling is a union-find over the intact bonds, done only when a bond
//! broke since the last labelling.

use crate::observables::FragmentStats;

/// Labels every node with its fragment id (the smallest node index of its component).
pub fn label_fragments(n_nodes: usize, bonds: &[[u32; 2]], intact: &[bool]) -> Vec<u32> {
    let mut labels = Vec::new();
    label_fragments_into(&mut labels, n_nodes, bonds, intact);
    labels
}

/// As [`label_fragments`], into a reused buffer (a running simulation relabels often).
pub fn label_fragments_into(
    parent: &mut Vec<u32>,
    n_nodes: usize,
    bonds: &[[u32; 2]],
    intact: &[bool],
) {
    parent.clear();
    parent.extend(0..n_nodes as u32);
    fn find(parent: &mut [u32], mut a: u32) -> u32 {
        while parent[a as usize] != a {
            let p = parent[a as usize];
            parent[a as usize] = parent[p as usize]; // path halving
            a = parent[a as usize];
        }
        a
    }
    for (b, &[i, j]) in bonds.iter().enumerate() {
        if !intact[b] {
            continue;
        }
        let (ri, rj) = (find(parent, i), find(parent, j));
        if ri != rj {
            // The smaller index stays root, so the root is the component's smallest index.
            let (lo, hi) = if ri < rj { (ri, rj) } else { (rj, ri) };
            parent[hi as usize] = lo;
        }
    }
    for i in 0..n_nodes as u32 {
        let r = find(parent, i);
        parent[i as usize] = r;
    }
}

/// n_fragments, M_max/M_tot and Mbar straight from the labels, without building and sorting
/// the list of fragments; `per_root` is a reused buffer.
pub fn fragment_stats(labels: &[u32], mass: &[f64], per_root: &mut Vec<f64>) -> FragmentStats {
    per_root.clear();
    per_root.resize(labels.len(), 0.0);
    for (i, &l) in labels.iter().enumerate() {
        per_root[l as usize] += mass[i];
    }
    let roots = || {
        labels
            .iter()
            .enumerate()
            .filter(|&(i, &l)| l as usize == i)
            .map(|(i, _)| (i, per_root[i]))
    };
    // The largest fragment (the smallest id among equals, as in the sorted list).
    let Some((big, m_max)) = roots().fold(None, |best: Option<(usize, f64)>, (i, m)| match best {
        Some((_, bm)) if bm >= m => best,
        _ => Some((i, m)),
    }) else {
        return FragmentStats::default();
    };
    let (mut n, mut m1, mut m2) = (0usize, 0.0f64, 0.0f64);
    for (i, m) in roots() {
        n += 1;
        if i != big {
            m1 += m;
            m2 += m * m;
        }
    }
    FragmentStats {
        n_fragments: n,
        m_max_over_m_tot: m_max / (m_max + m1),
        mbar: if m1 > 0.0 { m2 / m1 } else { 0.0 },
    }
}

/// Fragment masses, keyed by id, from labels and node masses; sorted by mass, largest first
/// (ties by id).
pub fn fragment_masses(labels: &[u32], mass: &[f64]) -> Vec<(u32, f64)> {
    let mut per_root = vec![0.0f64; labels.len()];
    for (i, &l) in labels.iter().enumerate() {
        per_root[l as usize] += mass[i];
    }
    let mut out: Vec<(u32, f64)> = labels
        .iter()
        .enumerate()
        .filter(|&(i, &l)| l as usize == i)
        .map(|(i, _)| (i as u32, per_root[i]))
        .collect();
    out.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_split() {
        let bonds = [[0, 1], [1, 2], [2, 3], [3, 4]];
        let labels = label_fragments(5, &bonds, &[true, false, true, true]);
        assert_eq!(labels, vec![0, 0, 2, 2, 2]);
        let m = fragment_masses(&labels, &[1.0; 5]);
        assert_eq!(m, vec![(2, 3.0), (0, 2.0)]);
    }

    #[test]
    fn stats_from_labels_equal_stats_from_the_sorted_masses() {
        // Fragments {0, 1}, {2}, {3, 4, 5}, {6}: masses 3, 7, 6, 0.5.
        let bonds = [[0, 1], [3, 4], [4, 5], [1, 2], [5, 6]];
        let labels = label_fragments(7, &bonds, &[true, true, true, false, false]);
        let mass = [1.0, 2.0, 7.0, 1.0, 2.0, 3.0, 0.5];
        let sorted: Vec<f64> = fragment_masses(&labels, &mass)
            .iter()
            .map(|f| f.1)
            .collect();
        assert_eq!(sorted, vec![7.0, 6.0, 3.0, 0.5]);
        let mut scratch = Vec::new();
        let s = fragment_stats(&labels, &mass, &mut scratch);
        assert_eq!(s, FragmentStats::from_masses(&sorted));
        assert_eq!(s.n_fragments, 4);
        assert!((s.m_max_over_m_tot - 7.0 / 16.5).abs() < 1e-15);
    }
}
