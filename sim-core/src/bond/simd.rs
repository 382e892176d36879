//! Numbers that are one value or four: each bond model's formulas are written once over
//! [`Real`], and run on `f64` (one bond) and on [`F4`] (four bonds, one per lane). The lanes
//! do the same operations in the same order as the scalar code (no reassociation; fused
//! multiply-adds only where a formula writes `mul_add`, on both paths: a fused operation is
//! rounded once, in hardware or not), so both paths give bit-identical results; inside a
//! function compiled for AVX2 and FMA the per-lane loops of [`F4`] become one vector
//! instruction each.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real number, or four of them.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    fn splat(v: f64) -> Self;
    fn sqrt(self) -> Self;
    /// max(self, 0) as `if self > 0 { self } else { 0 }` (the vector instruction's rule, so
    /// both paths agree even on NaN).
    fn max0(self) -> Self;
    /// The larger of the two, `if self > o { self } else { o }`.
    fn max(self, o: Self) -> Self;
    /// self * a + b with one rounding (a fused multiply-add: the same result on every path,
    /// in hardware or not).
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// self * a - b with one rounding (`mul_add` of -b: negation is exact).
    #[inline(always)]
    fn mul_sub(self, a: Self, b: Self) -> Self {
        self.mul_add(a, -b)
    }
    /// b - self * a with one rounding.
    #[inline(always)]
    fn neg_mul_add(self, a: Self, b: Self) -> Self {
        (-self).mul_add(a, b)
    }
}

impl Real for f64 {
    #[inline(always)]
    fn splat(v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max0(self) -> f64 {
        Real::max(self, 0.0)
    }
    #[inline(always)]
    fn max(self, o: f64) -> f64 {
        if self > o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn mul_add(self, a: f64, b: f64) -> f64 {
        f64::mul_add(self, a, b)
    }
}

/// Four lanes: an AVX register on x86-64 (its operations are used only inside functions
/// compiled for AVX2, after the CPU was checked), four plain values elsewhere.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub struct F4(pub(crate) std::arch::x86_64::__m256d);

#[cfg(target_arch = "x86_64")]
pub mod avx {
    use super::{Real, F4};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Neg, Sub};

    // SAFETY (every `unsafe` below): F4 values exist only inside the kernel's AVX2 path,
    // which runs after `is_x86_feature_detected!("avx2")`.
    macro_rules! op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for F4 {
                type Output = F4;
                #[inline(always)]
                fn $f(self, o: F4) -> F4 {
                    F4(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }
    op!(Add, add, _mm256_add_pd);
    op!(Sub, sub, _mm256_sub_pd);
    op!(Mul, mul, _mm256_mul_pd);
    op!(Div, div, _mm256_div_pd);

    impl Neg for F4 {
        type Output = F4;
        /// The sign bit flipped, as scalar negation does.
        #[inline(always)]
        fn neg(self) -> F4 {
            F4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl Real for F4 {
        #[inline(always)]
        fn splat(v: f64) -> F4 {
            F4(unsafe { _mm256_set1_pd(v) })
        }
        #[inline(always)]
        fn sqrt(self) -> F4 {
            F4(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn max0(self) -> F4 {
            self.max(F4::splat(0.0))
        }
        /// vmaxpd: `if a > b { a } else { b }`, NaN included.
        #[inline(always)]
        fn max(self, o: F4) -> F4 {
            F4(unsafe { _mm256_max_pd(self.0, o.0) })
        }
        /// vfmadd: used only inside functions compiled for FMA, after the CPU was checked.
        #[inline(always)]
        fn mul_add(self, a: F4, b: F4) -> F4 {
            F4(unsafe { _mm256_fmadd_pd(self.0, a.0, b.0) })
        }
        /// vfmsub: the same result as `mul_add` of -b, without the negation.
        #[inline(always)]
        fn mul_sub(self, a: F4, b: F4) -> F4 {
            F4(unsafe { _mm256_fmsub_pd(self.0, a.0, b.0) })
        }
        /// vfnmadd: the same result as `mul_add` of -self.
        #[inline(always)]
        fn neg_mul_add(self, a: F4, b: F4) -> F4 {
            F4(unsafe { _mm256_fnmadd_pd(self.0, a.0, b.0) })
        }
    }

    /// Four rows of four values each (one row per lane's record) turned into four F4s, one per
    /// column: the value at column c of every lane.
    ///
    /// # Safety
    /// AVX must be available.
    #[inline(always)]
    pub unsafe fn transpose4(q: [__m256d; 4]) -> [F4; 4] {
        unsafe {
            let t0 = _mm256_unpacklo_pd(q[0], q[1]); // a0 b0 a2 b2
            let t1 = _mm256_unpackhi_pd(q[0], q[1]); // a1 b1 a3 b3
            let t2 = _mm256_unpacklo_pd(q[2], q[3]);
            let t3 = _mm256_unpackhi_pd(q[2], q[3]);
            [
                F4(_mm256_permute2f128_pd::<0x20>(t0, t2)),
                F4(_mm256_permute2f128_pd::<0x20>(t1, t3)),
                F4(_mm256_permute2f128_pd::<0x31>(t0, t2)),
                F4(_mm256_permute2f128_pd::<0x31>(t1, t3)),
            ]
        }
    }

    /// Values 4 q .. 4 q + 3 of the four records at `p[l]` (unaligned), as four F4s, one per
    /// value.
    ///
    /// # Safety
    /// AVX must be available and every `p[l]` must point to 4 (q + 1) readable f64s.
    #[inline(always)]
    pub unsafe fn quad(p: &[*const f64; 4], q: usize) -> [F4; 4] {
        unsafe {
            transpose4([
                _mm256_loadu_pd(p[0].add(4 * q)),
                _mm256_loadu_pd(p[1].add(4 * q)),
                _mm256_loadu_pd(p[2].add(4 * q)),
                _mm256_loadu_pd(p[3].add(4 * q)),
            ])
        }
    }

    /// Three consecutive f64s at each `p[l]` as a vector of lanes (three masked loads that never
    /// read past the third value, and a transpose).
    ///
    /// # Safety
    /// AVX must be available and every `p[l]` must point to 3 readable f64s.
    #[inline(always)]
    pub unsafe fn gather3(p: &[*const f64; 4]) -> super::V<F4> {
        unsafe {
            let xyz = _mm256_set_epi64x(0, -1, -1, -1);
            // (No closures here: they would not be compiled for AVX, nor inlined.)
            let q = [
                _mm256_maskload_pd(p[0], xyz),
                _mm256_maskload_pd(p[1], xyz),
                _mm256_maskload_pd(p[2], xyz),
                _mm256_maskload_pd(p[3], xyz),
            ];
            let lo01 = _mm256_unpacklo_pd(q[0], q[1]); // x0 x1 z0 z1
            let hi01 = _mm256_unpackhi_pd(q[0], q[1]); // y0 y1 -  -
            let lo23 = _mm256_unpacklo_pd(q[2], q[3]);
            let hi23 = _mm256_unpackhi_pd(q[2], q[3]);
            super::V::new(
                F4(_mm256_permute2f128_pd::<0x20>(lo01, lo23)),
                F4(_mm256_permute2f128_pd::<0x20>(hi01, hi23)),
                F4(_mm256_permute2f128_pd::<0x31>(lo01, lo23)),
            )
        }
    }

    /// The 3-vectors of four consecutive records (x0 y0 z0 x1 y1 z1 ... z3, 12 f64s from `p`)
    /// as a vector of lanes: three loads and six shuffles.
    ///
    /// # Safety
    /// AVX must be available and `p` must point to 12 readable f64s.
    #[inline(always)]
    pub unsafe fn load_interleaved3(p: *const f64) -> super::V<F4> {
        unsafe {
            // [x0 y0 | z0 x1], [y1 z1 | x2 y2], [z2 x3 | y3 z3]
            let (r0, r1, r2) = (
                _mm256_loadu_pd(p),
                _mm256_loadu_pd(p.add(4)),
                _mm256_loadu_pd(p.add(8)),
            );
            let a = _mm256_permute2f128_pd::<0x30>(r0, r1); // x0 y0 x2 y2
            let b = _mm256_permute2f128_pd::<0x21>(r0, r2); // z0 x1 z2 x3
            let c = _mm256_permute2f128_pd::<0x30>(r1, r2); // y1 z1 y3 z3
            super::V::new(
                F4(_mm256_blend_pd::<0b1010>(a, b)),
                F4(_mm256_shuffle_pd::<0b0101>(a, c)),
                F4(_mm256_blend_pd::<0b1010>(b, c)),
            )
        }
    }

    /// The inverse of [`load_interleaved3`]: the lanes of `v` as the 3-vectors of four
    /// consecutive records, 12 f64s from `p` (six shuffles and three stores).
    ///
    /// # Safety
    /// AVX must be available and `p` must point to 12 writable f64s.
    #[inline(always)]
    pub unsafe fn store_interleaved3(p: *mut f64, v: super::V<F4>) {
        unsafe {
            let (x, y, z) = (v.x.0, v.y.0, v.z.0);
            let a = _mm256_unpacklo_pd(x, y); // x0 y0 x2 y2
            let b = _mm256_blend_pd::<0b1010>(z, x); // z0 x1 z2 x3
            let c = _mm256_unpackhi_pd(y, z); // y1 z1 y3 z3
            _mm256_storeu_pd(p, _mm256_permute2f128_pd::<0x20>(a, b));
            _mm256_storeu_pd(p.add(4), _mm256_permute2f128_pd::<0x30>(c, a));
            _mm256_storeu_pd(p.add(8), _mm256_permute2f128_pd::<0x31>(b, c));
        }
    }

    /// The inverse of [`quad`] of the first four values: lane l of each of the four values
    /// written to `p[l]`.
    ///
    /// # Safety
    /// AVX must be available and every `p[l]` must point to 4 writable f64s.
    #[inline(always)]
    pub unsafe fn store4(p: &[*mut f64; 4], v: [F4; 4]) {
        unsafe {
            let rows = transpose4([v[0].0, v[1].0, v[2].0, v[3].0]);
            for l in 0..4 {
                _mm256_storeu_pd(p[l], rows[l].0);
            }
        }
    }

    impl F4 {
        #[inline(always)]
        pub fn new(a: [f64; 4]) -> F4 {
            F4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        /// Whether every lane is finite: |x| < infinity (false for NaN).
        #[inline(always)]
        pub fn all_finite(self) -> bool {
            unsafe {
                let abs = _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0);
                let finite = _mm256_cmp_pd::<_CMP_LT_OQ>(abs, _mm256_set1_pd(f64::INFINITY));
                _mm256_movemask_pd(finite) == 15
            }
        }
        /// Whether every lane of `self` is less than that of `o` (false where either is NaN).
        #[inline(always)]
        pub fn all_less(self, o: F4) -> bool {
            unsafe { _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0)) == 15 }
        }
        /// Whether any lane of `self` is greater than that of `o` (false where either is NaN).
        #[inline(always)]
        pub fn any_greater(self, o: F4) -> bool {
            unsafe { _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0)) != 0 }
        }
        /// Whether any lane of `self` is greater than or equal to that of `o` (false where
        /// either is NaN).
        #[inline(always)]
        pub fn any_greater_or_equal(self, o: F4) -> bool {
            unsafe { _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_GE_OQ>(self.0, o.0)) != 0 }
        }
        #[inline(always)]
        pub fn lanes(self) -> [f64; 4] {
            let mut a = [0.0; 4];
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        /// Writes the four values to `a` (one vector store).
        #[inline(always)]
        pub fn store(self, a: &mut [f64; 4]) {
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
        }
    }

    /// The four lanes of `v` as four rows (x_l, y_l, z_l, 0), one per lane, in registers.
    #[inline(always)]
    pub fn rows(v: super::V<F4>) -> [F4; 4] {
        // SAFETY: see the module's note.
        unsafe { transpose4([v.x.0, v.y.0, v.z.0, _mm256_setzero_pd()]) }
    }
}

#[cfg(not(target_arch = "x86_64"))]
#[derive(Clone, Copy, Debug)]
pub struct F4([f64; 4]);

#[cfg(not(target_arch = "x86_64"))]
pub(crate) mod plain {
    use super::{Real, F4};
    use std::ops::{Add, Div, Mul, Neg, Sub};

    macro_rules! lanewise {
        ($tr:ident, $f:ident, $op:tt) => {
            impl $tr for F4 {
                type Output = F4;
                #[inline(always)]
                fn $f(self, o: F4) -> F4 {
                    let (a, b) = (self.0, o.0);
                    F4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
                }
            }
        };
    }
    lanewise!(Add, add, +);
    lanewise!(Sub, sub, -);
    lanewise!(Mul, mul, *);
    lanewise!(Div, div, /);

    impl Neg for F4 {
        type Output = F4;
        #[inline(always)]
        fn neg(self) -> F4 {
            let a = self.0;
            F4([-a[0], -a[1], -a[2], -a[3]])
        }
    }

    impl Real for F4 {
        #[inline(always)]
        fn splat(v: f64) -> F4 {
            F4([v; 4])
        }
        #[inline(always)]
        fn sqrt(self) -> F4 {
            let a = self.0;
            F4([a[0].sqrt(), a[1].sqrt(), a[2].sqrt(), a[3].sqrt()])
        }
        #[inline(always)]
        fn max0(self) -> F4 {
            self.max(F4([0.0; 4]))
        }
        #[inline(always)]
        fn max(self, o: F4) -> F4 {
            let (a, b) = (self.0, o.0);
            F4([
                Real::max(a[0], b[0]),
                Real::max(a[1], b[1]),
                Real::max(a[2], b[2]),
                Real::max(a[3], b[3]),
            ])
        }
        #[inline(always)]
        fn mul_add(self, a: F4, b: F4) -> F4 {
            let (s, a, b) = (self.0, a.0, b.0);
            F4([
                s[0].mul_add(a[0], b[0]),
                s[1].mul_add(a[1], b[1]),
                s[2].mul_add(a[2], b[2]),
                s[3].mul_add(a[3], b[3]),
            ])
        }
    }

    impl F4 {
        pub fn new(a: [f64; 4]) -> F4 {
            F4(a)
        }
        /// Whether any lane of `self` is greater than that of `o` (false where either is NaN).
        pub fn any_greater(self, o: F4) -> bool {
            (0..4).any(|l| self.0[l] > o.0[l])
        }
        /// Whether any lane of `self` is greater than or equal to that of `o` (false where
        /// either is NaN).
        pub fn any_greater_or_equal(self, o: F4) -> bool {
            (0..4).any(|l| self.0[l] >= o.0[l])
        }
        pub fn lanes(self) -> [f64; 4] {
            self.0
        }
        /// Writes the four values to `a`.
        pub fn store(self, a: &mut [f64; 4]) {
            *a = self.0;
        }
    }

    /// The four lanes of `v` as four rows (x_l, y_l, z_l, 0), one per lane.
    pub fn rows(v: super::V<F4>) -> [F4; 4] {
        let (x, y, z) = (v.x.0, v.y.0, v.z.0);
        let row = |l: usize| F4([x[l], y[l], z[l], 0.0]);
        [row(0), row(1), row(2), row(3)]
    }
}

/// Whether this CPU runs the four-lane paths: AVX2 for the lanes and FMA for their fused
/// multiply-adds (every x86-64 CPU with AVX2 in use today has both).
#[cfg(target_arch = "x86_64")]
pub fn lanes_available() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// A 3-vector of [`Real`]s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V<R> {
    pub x: R,
    pub y: R,
    pub z: R,
}

impl<R: Real> V<R> {
    #[inline(always)]
    pub fn new(x: R, y: R, z: R) -> V<R> {
        V { x, y, z }
    }
    /// x x' + y y' + z z', with fused multiply-adds.
    #[inline(always)]
    pub fn dot(self, o: V<R>) -> R {
        self.z.mul_add(o.z, self.y.mul_add(o.y, self.x * o.x))
    }
    /// With one fused multiply-subtract per component.
    #[inline(always)]
    pub fn cross(self, o: V<R>) -> V<R> {
        V::new(
            self.y.mul_sub(o.z, o.y * self.z),
            self.z.mul_sub(o.x, o.z * self.x),
            self.x.mul_sub(o.y, o.x * self.y),
        )
    }
    #[inline(always)]
    pub fn length_squared(self) -> R {
        self.dot(self)
    }
    #[inline(always)]
    pub fn scale(self, s: R) -> V<R> {
        V::new(self.x * s, self.y * s, self.z * s)
    }
    /// self s + b, fused.
    #[inline(always)]
    pub fn mul_add(self, s: R, b: V<R>) -> V<R> {
        V::new(
            self.x.mul_add(s, b.x),
            self.y.mul_add(s, b.y),
            self.z.mul_add(s, b.z),
        )
    }
    /// self s - b, fused.
    #[inline(always)]
    pub fn mul_sub(self, s: R, b: V<R>) -> V<R> {
        V::new(
            self.x.mul_sub(s, b.x),
            self.y.mul_sub(s, b.y),
            self.z.mul_sub(s, b.z),
        )
    }
    /// b - self s, fused.
    #[inline(always)]
    pub fn neg_mul_add(self, s: R, b: V<R>) -> V<R> {
        V::new(
            self.x.neg_mul_add(s, b.x),
            self.y.neg_mul_add(s, b.y),
            self.z.neg_mul_add(s, b.z),
        )
    }
}

impl<R: Real> Add for V<R> {
    type Output = V<R>;
    #[inline(always)]
    fn add(self, o: V<R>) -> V<R> {
        V::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl<R: Real> Sub for V<R> {
    type Output = V<R>;
    #[inline(always)]
    fn sub(self, o: V<R>) -> V<R> {
        V::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl<R: Real> Neg for V<R> {
    type Output = V<R>;
    #[inline(always)]
    fn neg(self) -> V<R> {
        V::new(-self.x, -self.y, -self.z)
    }
}

impl V<f64> {
    #[inline(always)]
    pub fn from_array(a: [f64; 3]) -> V<f64> {
        V::new(a[0], a[1], a[2])
    }
    #[inline(always)]
    pub fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
}

impl V<F4> {
    /// Lane l of each vector from `f(l)`.
    #[inline(always)]
    pub fn gather(f: impl Fn(usize) -> [f64; 3]) -> V<F4> {
        let a = [f(0), f(1), f(2), f(3)];
        V::new(
            F4::new([a[0][0], a[1][0], a[2][0], a[3][0]]),
            F4::new([a[0][1], a[1][1], a[2][1], a[3][1]]),
            F4::new([a[0][2], a[1][2], a[2][2], a[3][2]]),
        )
    }
    /// The four lanes as rows (x_l, y_l, z_l, 0), in registers where AVX2 runs: what the
    /// accumulators add with one instruction per lane.
    #[inline(always)]
    pub fn rows(self) -> [F4; 4] {
        #[cfg(target_arch = "x86_64")]
        return avx::rows(self);
        #[cfg(not(target_arch = "x86_64"))]
        return plain::rows(self);
    }
    /// The four lanes as arrays.
    #[inline(always)]
    pub fn lanes(self) -> [[f64; 3]; 4] {
        let (x, y, z) = (self.x.lanes(), self.y.lanes(), self.z.lanes());
        [0, 1, 2, 3].map(|l| [x[l], y[l], z[l]])
    }
}

/// A rotation matrix as its three columns (glam's column-major `DMat3` order).
#[derive(Clone, Copy, Debug)]
pub struct M<R> {
    pub cols: [V<R>; 3],
}

impl<R: Real> M<R> {
    /// The matrix times v, summed column by column with fused multiply-adds.
    #[inline(always)]
    pub fn apply(&self, v: V<R>) -> V<R> {
        let [a, b, c] = self.cols;
        V::new(
            c.x.mul_add(v.z, b.x.mul_add(v.y, a.x * v.x)),
            c.y.mul_add(v.z, b.y.mul_add(v.y, a.y * v.x)),
            c.z.mul_add(v.z, b.z.mul_add(v.y, a.z * v.x)),
        )
    }
}

impl M<f64> {
    #[inline(always)]
    pub fn from_cols_array(m: &[f64; 9]) -> M<f64> {
        M {
            cols: [
                V::new(m[0], m[1], m[2]),
                V::new(m[3], m[4], m[5]),
                V::new(m[6], m[7], m[8]),
            ],
        }
    }
}

#[cfg(test)]
#[path = "simd_tests.rs"]
mod tests;
