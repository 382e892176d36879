//! The lane type against the scalar code and glam, bit for bit.

use super::*;

/// The four lanes compute exactly what the scalar code computes, lane by lane (max with a
/// NaN and a negative square root included).
#[test]
fn lanes_equal_scalars_bit_for_bit() {
    #[cfg(target_arch = "x86_64")]
    if !crate::bond::simd::lanes_available() {
        return;
    }
    let a = [0.3, -1.7, 2.5e-7, f64::NAN];
    let b = [1.1, 0.2, -3.3, 1e-3];
    let f = |x: f64, y: f64| (x * y - x / y).sqrt().max0().max(y) + (-x);
    let lanes = {
        let (x, y) = (F4::new(a), F4::new(b));
        ((x * y - x / y).sqrt().max0().max(y) + (-x)).lanes()
    };
    for l in 0..4 {
        let want = f(a[l], b[l]);
        if want.is_nan() {
            // A NaN's sign bit may differ (the scalar and vector units make different
            // default NaNs); it is a NaN either way, and a NaN ends the run as diverged.
            assert!(lanes[l].is_nan(), "lane {l}");
        } else {
            assert_eq!(lanes[l].to_bits(), want.to_bits(), "lane {l}");
        }
    }
    let u = V::gather(|l| [a[l], b[l], a[l] * b[l]]);
    let w = V::gather(|l| [b[l], a[l], 1.0]);
    let c = u.cross(w).lanes();
    for l in 0..4 {
        let s = V::from_array([a[l], b[l], a[l] * b[l]]).cross(V::from_array([b[l], a[l], 1.0]));
        assert_eq!(c[l].map(f64::to_bits), s.to_array().map(f64::to_bits));
    }
}

/// The matrix product is glam's to round-off (it fuses the multiply-adds glam rounds twice)
/// and its fused sums to the bit.
#[test]
fn matrix_times_vector_is_glams() {
    let q = glam::DQuat::from_axis_angle(glam::DVec3::new(1.0, 2.0, 3.0).normalize(), 0.3);
    let m = glam::DMat3::from_quat(q);
    let v = glam::DVec3::new(0.2, -0.7, 1.9);
    let ours = M::from_cols_array(&m.to_cols_array()).apply(V::from_array(v.to_array()));
    let glams = (m * v).to_array();
    let (a, b, c) = (
        m.x_axis.to_array(),
        m.y_axis.to_array(),
        m.z_axis.to_array(),
    );
    for (r, (ours, glams)) in ours.to_array().into_iter().zip(glams).enumerate() {
        let fused = c[r].mul_add(v.z, b[r].mul_add(v.y, a[r] * v.x));
        assert_eq!(ours.to_bits(), fused.to_bits(), "row {r}");
        assert!((ours - glams).abs() <= 4.0 * f64::EPSILON, "row {r}");
    }
}
