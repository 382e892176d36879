//! Internal pressure: each triangle's current area vector, split among its corners.
//!
//! Node i receives F_i = P0 * sum_t s_ti a_t, with a_t = (x_b - x_a) x (x_c - x_a) / 2 the current
//! area vector of triangle t and s_ti the circumcentric fraction of corner i in the *initial*
//! triangle (or 1/3 for the barycentric split). The table stores, per node, the other two
//! corners of each incident triangle in counter-clockwise order, so the node can evaluate a_t
//! from its own point of view without any scatter.

use crate::config::PressureSplit;
use crate::geometry::Mesh;

/// Per-node table of incident triangles (live ones first, for venting).
#[derive(Clone, Debug)]
pub struct TriangleTable {
    pub start: Vec<u32>,
    pub live: Vec<u32>,
    /// The next corner after the node (counter-clockwise).
    pub next: Vec<u32>,
    /// The corner after that.
    pub prev: Vec<u32>,
    /// Share s_ti of the node in the triangle, times 1/2 (so s * cross = s_ti * a_t).
    pub half_share: Vec<f64>,
    pub triangle: Vec<u32>,
}

impl TriangleTable {
    pub fn new(mesh: &Mesh, split: PressureSplit) -> TriangleTable {
        let n = mesh.n_nodes();
        let mut start = vec![0u32; n + 1];
        for t in &mesh.triangles {
            for &a in t {
                start[a as usize + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let m = start[n] as usize;
        let mut tt = TriangleTable {
            live: (0..n).map(|i| start[i + 1] - start[i]).collect(),
            start,
            next: vec![0; m],
            prev: vec![0; m],
            half_share: vec![0.0; m],
            triangle: vec![0; m],
        };
        let mut fill: Vec<u32> = tt.start[..n].to_vec();
        for (ti, t) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                let me = t[k] as usize;
                let e = fill[me] as usize;
                fill[me] += 1;
                tt.next[e] = t[(k + 1) % 3];
                tt.prev[e] = t[(k + 2) % 3];
                let share = match split {
                    PressureSplit::Voronoi => mesh.fractions[ti][k],
                    PressureSplit::Barycentric => 1.0 / 3.0,
                };
                tt.half_share[e] = 0.5 * share;
                tt.triangle[e] = ti as u32;
            }
        }
        tt
    }

    /// Stops triangle `tri` from carrying pressure at corner `node` (venting).
    pub fn remove(&mut self, node: u32, tri: u32) {
        let n = node as usize;
        let s = self.start[n] as usize;
        let live = self.live[n] as usize;
        if let Some(pos) = (s..s + live).find(|&e| self.triangle[e] == tri) {
            let last = s + live - 1;
            self.next.swap(pos, last);
            self.prev.swap(pos, last);
            self.half_share.swap(pos, last);
            self.triangle.swap(pos, last);
            self.live[n] -= 1;
        }
    }
}
