//! Fragments: connected components of nodes over intact bonds.
//!
//! A fragment's id is the smallest node index in it, so ids are stable over time and a split
//! keeps one child's id. Labelling is a union-find over the intact bonds, done only when a bond
//! broke since the last labelling.

/// Labels every node with its fragment id (the smallest node index of its component).
pub fn label_fragments(n_nodes: usize, bonds: &[[u32; 2]], intact: &[bool]) -> Vec<u32> {
    let mut parent: Vec<u32> = (0..n_nodes as u32).collect();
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
        let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
        if ri != rj {
            // The smaller index stays root, so the root is the component's smallest index.
            let (lo, hi) = if ri < rj { (ri, rj) } else { (rj, ri) };
            parent[hi as usize] = lo;
        }
    }
    for i in 0..n_nodes as u32 {
        let r = find(&mut parent, i);
        parent[i as usize] = r;
    }
    parent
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
}
