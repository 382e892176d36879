//! Internal pressure: each triangle's current area vector, split among its corners.
//!
//! Node i receives F_i = P0 * sum_t s_ti a_t, with a_t = (x_b - x_a) x (x_c - x_a) / 2 the current
//! area vector of triangle t and s_ti the circumcentric fraction of corner i in the *initial*
//! triangle (or 1/3 for the barycentric split). The table stores, per node, the other two
//! corners of each incident triangle in counter-clockwise order, so the node can evaluate a_t
//! from its own point of view without any scatter.
//!
//! Torn elements: a triangle with a broken edge keeps carrying P0, but once its corners are
//! pulled apart it does so on at most twice the area it could have as intact material,
//! |a_t| <= 2 (1 + eps_c)^2 |a_t0|, along its current orientation. Without that cap a triangle
//! stretched across the gap between two separating fragments would grow without bound, and so
//! would the force on it (d'' ~ d^2: a blow-up in finite time, a few R/c after the break-up).
//! While no torn triangle reaches its cap the surface is closed and the forces sum to zero; a
//! capped triangle no longer closes it, which stands for the gas escaping through the gap
//! (the gas itself, and the momentum it carries, are not modelled). `vent` removes torn
//! triangles altogether.
//!
//! Leaking gas (`leak_speed` u > 0): the gas escapes through the torn triangles, so the pressure
//! falls as dP/dt = -u c A_open P / V0, with A_open the initial area of the triangles that have
//! a broken edge and V0 the initial enclosed volume (an orifice's outflow, proportional to its
//! area and to the pressure, in a vessel of fixed volume). Between two steps A_open is fixed,
//! so each step multiplies P by exp(-u c A_open dt / V0) exactly. With u = 0 (the default) the
//! gas is sealed and P0 acts for the whole run, as in the paper.
//!
//! Escaping gas (`escape_fraction` f): the gas acts only while the shell still holds it. Once
//! A_open exceeds f times the shell's rest area, the pressure drops to zero for good: a vessel
//! torn open that far has lost its gas within about the time a pressure wave takes to cross it,
//! short against the fragments' flight. The time of the drop is reported (`escape_time`).

use super::traits::Load;
use crate::config::PressureSplit;
use crate::geometry::voronoi::V3;
use crate::geometry::Mesh;

/// An internal pressure on the current surface: P0, or falling from P0 as the gas leaks.
#[derive(Clone, Debug)]
pub struct Pressure {
    /// The pressure now (Pa): P0 at the start.
    pub pressure: f64,
    pub triangles: TriangleTable,
    /// Torn triangles stop carrying pressure (instead of carrying it on a capped area).
    pub vent: bool,
    /// u c / V0 (1/(m^2 s)): the pressure's decay rate per unit of open area. 0: sealed.
    pub leak_rate: f64,
    /// A_open (m^2): the initial area of the triangles with a broken edge.
    pub open_area: f64,
    /// The open area (m^2) past which the gas has escaped (infinite: never).
    pub escape_area: f64,
    /// Whether the gas has escaped (the pressure is zero from then on).
    pub escaped: bool,
}

impl Pressure {
    /// A sealed gas at `pressure` (Pa).
    pub fn new(pressure: f64, triangles: TriangleTable, vent: bool) -> Pressure {
        Pressure {
            pressure,
            triangles,
            vent,
            leak_rate: 0.0,
            open_area: 0.0,
            escape_area: f64::INFINITY,
            escaped: false,
        }
    }

    /// The gas escapes once the open area exceeds `area` (m^2).
    pub fn escaping_at(mut self, area: f64) -> Pressure {
        self.escape_area = area;
        self
    }

    /// The gas leaks at `speed` (m/s) out of the `volume` (m^3) the shell encloses at rest.
    pub fn leaking(mut self, speed: f64, volume: f64) -> Pressure {
        self.leak_rate = speed / volume;
        self
    }
}

/// The volume a closed triangulated surface encloses (its triangles counter-clockwise seen
/// from outside): the sum of the signed tetrahedra from the origin.
pub fn enclosed_volume(mesh: &Mesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| glam::DVec3::from_array(mesh.positions[i as usize]));
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

impl Load for Pressure {
    const ACTS: bool = true;

    /// P0 sum_t s_ti a_t over the live triangles of node i, each seen from i (a_t from the
    /// other two corners in counter-clockwise order), a torn one on its capped area.
    #[inline(always)]
    fn force(&self, i: usize, x: &[V3], _v: &[V3]) -> V3 {
        let t = &self.triangles;
        let xi = x[i];
        let mut fp = [0.0f64; 3];
        let ts = t.start[i] as usize;
        for e in ts..ts + t.live[i] as usize {
            let xa = x[t.next[e] as usize];
            let xb = x[t.prev[e] as usize];
            let u = [xa[0] - xi[0], xa[1] - xi[1], xa[2] - xi[2]];
            let w = [xb[0] - xi[0], xb[1] - xi[1], xb[2] - xi[2]];
            let c = [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ];
            let c2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
            let mut h = t.half_share[e];
            if c2 > t.cap2[e] {
                // A torn element: carry pressure on its capped area only.
                h *= (t.cap2[e] / c2).sqrt();
            }
            fp[0] += h * c[0];
            fp[1] += h * c[1];
            fp[2] += h * c[2];
        }
        let p = self.pressure;
        [fp[0] * p, fp[1] * p, fp[2] * p]
    }

    /// The two triangles of the bond tear (or vent) at each of their corners; the first tear
    /// of a triangle opens its area to the leak.
    fn bond_broken(&mut self, bond: usize, mesh: &Mesh) {
        for &t in &mesh.bond_triangles[bond] {
            // (+= 0 for a triangle already open.)
            self.open_area += std::mem::take(&mut self.triangles.closed_area[t as usize]);
            for &c in &mesh.triangles[t as usize] {
                if self.vent {
                    self.triangles.remove(c, t);
                } else {
                    self.triangles.tear(c, t);
                }
            }
        }
        if self.open_area > self.escape_area {
            self.escaped = true;
            self.pressure = 0.0;
        }
    }

    /// The gas leaks for `dt` through the open area.
    fn elapse(&mut self, dt: f64) {
        if self.leak_rate > 0.0 && self.open_area > 0.0 {
            self.pressure *= (-self.leak_rate * self.open_area * dt).exp();
        }
    }
}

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
    /// Largest |(x_b - x_a) x (x_c - x_a)|^2 the element may carry: infinite while all its
    /// edges are intact, (2 (1 + eps_c)^2 A_0)^2 once one broke (see [`TriangleTable::tear`]).
    pub cap2: Vec<f64>,
    /// The torn-element cap of each triangle.
    torn_cap2: Vec<f64>,
    pub triangle: Vec<u32>,
    /// Each triangle's rest area (m^2) while all its edges are intact, 0 once one broke.
    pub closed_area: Vec<f64>,
}

impl TriangleTable {
    /// `breaking_strain` is per bond; each triangle's cap uses the largest of its edges.
    pub fn new(mesh: &Mesh, split: PressureSplit, breaking_strain: &[f64]) -> TriangleTable {
        let n = mesh.n_nodes();
        let mut tri_eps = vec![0.0f64; mesh.triangles.len()];
        for (b, ts) in mesh.bond_triangles.iter().enumerate() {
            for &t in ts {
                tri_eps[t as usize] = tri_eps[t as usize].max(breaking_strain[b]);
            }
        }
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
            cap2: vec![f64::INFINITY; m],
            torn_cap2: vec![0.0; mesh.triangles.len()],
            triangle: vec![0; m],
            closed_area: mesh.triangle_areas(),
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
                let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
                let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
                let cr = [
                    u[1] * w[2] - u[2] * w[1],
                    u[2] * w[0] - u[0] * w[2],
                    u[0] * w[1] - u[1] * w[0],
                ];
                let grow = 2.0 * (1.0 + tri_eps[ti]).powi(2);
                tt.torn_cap2[ti] = (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]) * grow * grow;
                tt.triangle[e] = ti as u32;
            }
        }
        tt
    }

    /// Marks triangle `tri` as torn at corner `node`: from now on its area is capped.
    pub fn tear(&mut self, node: u32, tri: u32) {
        let n = node as usize;
        let s = self.start[n] as usize;
        let live = self.live[n] as usize;
        if let Some(pos) = (s..s + live).find(|&e| self.triangle[e] == tri) {
            self.cap2[pos] = self.torn_cap2[tri as usize];
        }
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
            self.cap2.swap(pos, last);
            self.triangle.swap(pos, last);
            self.live[n] -= 1;
        }
    }
}
