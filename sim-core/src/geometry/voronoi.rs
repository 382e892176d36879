//! The spherical Voronoi diagram dual to the triangulation, and the circumcentric split of each
//! (flat) triangle among its corners.
//!
//! Voronoi vertices are the spherical circumcentres of the triangles; the Voronoi edge of bond ij
//! joins the circumcentres of the two triangles sharing ij; the Voronoi cell of node i is the
//! fan of triangles (i, C_t2, C_t1) over its bonds ij, with C_t1, C_t2 the circumcentres of the
//! two triangles of the bond.
//! Areas are computed on the sphere, exactly up to round-off, so they sum to 4 pi R^2.

use glam::DVec3;

/// A point or vector as the meshes and the kernels store it.
pub type V3 = [f64; 3];

/// `a / |a|` (a division, not glam's multiplication by the reciprocal: the tessellation's
/// numbers stay the same to the bit).
#[inline]
pub fn unit(a: DVec3) -> DVec3 {
    a / a.length()
}

/// Signed solid angle of the spherical triangle with unit-vector corners (Van Oosterom and
/// Strackee): positive when the corners run counter-clockwise seen from outside.
#[inline]
pub fn solid_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let num = a.dot(b.cross(c));
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    2.0 * num.atan2(den)
}

/// Unit spherical circumcentre of the outward-oriented triangle (a, b, c).
#[inline]
pub fn circumcentre(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    unit((b - a).cross(c - a))
}

/// Circumcentric (Voronoi) fractions of the flat triangle (a, b, c): the share of its area that
/// lies closer to each corner, by the cotangent formula. Signed (negative at the far corners of
/// an obtuse triangle); they sum to 1.
pub fn circumcentric_fractions(a: DVec3, b: DVec3, c: DVec3) -> [f64; 3] {
    let ab = b - a;
    let ac = c - a;
    let bc = c - b;
    let n = ab.cross(ac);
    let four_a2 = n.dot(n); // (2 area)^2
                            // (2A) cot(angle at a) = ab . ac, etc.
    let cot_a = ab.dot(ac);
    let cot_b = -ab.dot(bc);
    let cot_c = ac.dot(bc);
    let (lab, lac, lbc) = (ab.dot(ab), ac.dot(ac), bc.dot(bc));
    // Area of a's piece = (|ab|^2 cot C + |ac|^2 cot B) / 8; divided by the area A.
    let s = |l1: f64, c1: f64, l2: f64, c2: f64| (l1 * c1 + l2 * c2) / (4.0 * four_a2);
    [
        s(lab, cot_c, lac, cot_b),
        s(lab, cot_c, lbc, cot_a),
        s(lac, cot_b, lbc, cot_a),
    ]
}

/// Arc length, on the unit sphere, between two unit vectors.
#[inline]
pub fn arc(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fractions_sum_to_one_and_match_the_equilateral_case() {
        let f = circumcentric_fractions(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 3f64.sqrt() / 2.0, 0.0),
        );
        for x in f {
            assert!((x - 1.0 / 3.0).abs() < 1e-14);
        }
        // Right triangle: the circumcentre is the hypotenuse midpoint; corner b (right angle)
        // owns half, the others a quarter each.
        let f = circumcentric_fractions(DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0));
        assert!(
            (f[0] - 0.25).abs() < 1e-14
                && (f[1] - 0.5).abs() < 1e-14
                && (f[2] - 0.25).abs() < 1e-14
        );
        let f = circumcentric_fractions(
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(1.7, -0.2, 0.0),
            DVec3::new(0.2, 0.1, -2.0),
        );
        assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn octant_solid_angle_is_an_eighth_of_the_sphere() {
        let w = solid_angle(DVec3::X, DVec3::Y, DVec3::Z);
        assert!((w - std::f64::consts::PI / 2.0).abs() < 1e-14);
        let w = solid_angle(DVec3::Y, DVec3::X, DVec3::Z);
        assert!((w + std::f64::consts::PI / 2.0).abs() < 1e-14);
    }
}
