//! Spherical Delaunay triangulation (= convex hull of points on a sphere).
//!
//! Method: stereographic projection. One data point is taken as the pole and every other point
//! is projected from it onto the plane through the centre. The projection maps circles on the
//! sphere to circles in the plane and keeps "inside", so the planar Delaunay triangulation of
//! the projected points is the spherical Delaunay triangulation minus the triangles at the pole;
//! those are the convex-hull edges of the planar set joined to the pole. The planar part is done
//! by `spade` (robust predicates, O(N log N) bulk loading).

use super::voronoi::unit;
use glam::DVec3;
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation as _};

/// Why a point set could not be triangulated.
#[derive(Debug, Clone, PartialEq)]
pub enum TriangulationError {
    TooFewPoints(usize),
    /// Two points coincide (or all points lie on one circle): no closed triangulation exists.
    Degenerate(String),
}

impl std::fmt::Display for TriangulationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TriangulationError::TooFewPoints(n) => {
                write!(f, "nodes: need at least 4 points, got {n}")
            }
            TriangulationError::Degenerate(why) => write!(f, "degenerate point set: {why}"),
        }
    }
}

struct Projected {
    pos: Point2<f64>,
    index: u32,
}

impl HasPosition for Projected {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.pos
    }
}

/// Triangles of the spherical Delaunay triangulation of `points` (all at the same distance from
/// the origin), each oriented counter-clockwise seen from outside.
pub fn triangulate_sphere(points: &[[f64; 3]]) -> Result<Vec<[u32; 3]>, TriangulationError> {
    let n = points.len();
    if n < 4 {
        return Err(TriangulationError::TooFewPoints(n));
    }
    let pole_index = 0usize;
    let at = |i: usize| DVec3::from_array(points[i]);
    let r = at(pole_index).length();
    let pole = at(pole_index) / r;
    // Orthonormal basis (e1, e2) of the projection plane.
    let helper = if pole.x.abs() < 0.9 {
        DVec3::X
    } else {
        DVec3::Y
    };
    let e1 = unit(pole.cross(helper));
    let e2 = pole.cross(e1);
    let tiny = spade::MIN_ALLOWED_VALUE * 1e3;
    let mut projected = Vec::with_capacity(n - 1);
    for (i, p) in points.iter().enumerate() {
        if i == pole_index {
            continue;
        }
        let q = DVec3::from_array(*p) / r;
        let denom = 1.0 - q.dot(pole);
        if denom <= 0.0 {
            return Err(TriangulationError::Degenerate(format!(
                "point {i} coincides with point {pole_index}"
            )));
        }
        let clean = |x: f64| if x.abs() < tiny { 0.0 } else { x };
        projected.push(Projected {
            pos: Point2::new(clean(q.dot(e1) / denom), clean(q.dot(e2) / denom)),
            index: i as u32,
        });
    }
    let dt: DelaunayTriangulation<Projected> = DelaunayTriangulation::bulk_load(projected)
        .map_err(|e| TriangulationError::Degenerate(format!("{e:?}")))?;
    if dt.num_vertices() != n - 1 {
        return Err(TriangulationError::Degenerate(format!(
            "{} points coincide with others",
            n - 1 - dt.num_vertices()
        )));
    }
    if dt.num_inner_faces() == 0 {
        return Err(TriangulationError::Degenerate(
            "all points lie on one circle".into(),
        ));
    }
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(2 * n - 4);
    for face in dt.inner_faces() {
        let [a, b, c] = face.vertices();
        triangles.push([a.data().index, b.data().index, c.data().index]);
    }
    // Hull edges of the planar set, each joined to the pole. `d` is the hull edge directed so
    // that the inner triangle lies on its left; the pole triangle runs the edge the other way.
    for e in dt.convex_hull() {
        let d = if e.face().is_outer() { e.rev() } else { e };
        let [from, to] = d.vertices();
        triangles.push([to.data().index, from.data().index, pole_index as u32]);
    }
    // The projection keeps orientation for all triangles alike: fix it globally to outward,
    // judged against the centroid of all points (inside the hull even if the origin is not).
    let g = points.iter().map(|&p| DVec3::from_array(p)).sum::<DVec3>() / n as f64;
    let volume_sign: f64 = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| at(i as usize) - g);
            a.cross(b).dot(c)
        })
        .sum();
    if volume_sign < 0.0 {
        for t in triangles.iter_mut() {
            t.swap(1, 2);
        }
    }
    if triangles.len() != 2 * n - 4 {
        return Err(TriangulationError::Degenerate(format!(
            "expected {} triangles, got {}",
            2 * n - 4,
            triangles.len()
        )));
    }
    Ok(triangles)
}

/// Unique undirected edges of a closed triangulation, each as (low, high), sorted.
pub fn edges_of(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut edges: Vec<[u32; 2]> = Vec::with_capacity(triangles.len() * 3 / 2);
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a < b {
                edges.push([a, b]);
            }
        }
    }
    edges.sort_unstable();
    edges
}
