//! Sine and cosine: [`sin_cos`], with a stated accuracy per scalar type.
//!
//! `f64`: Cody–Waite reduction by `π/2` and fdlibm's minimax kernels, within
//! `2^-52` of the exact values for `|x| ≤ 2^20` (libm beyond). `f32`: a
//! single-precision Cody–Waite reduction (Payne–Hanek beyond 8192 rad) and
//! Cephes' minimax kernels, within `1e-7` for every finite `x`, with no
//! `f64` arithmetic (the Cortex-M4F's FPU is single precision) and no
//! `libm`. Both are branch bounded, use no allocation and never panic.

use super::Real;

/// `(sin x, cos x)` for `x` in radians: the trigonometry of the crate.
///
/// Accuracy (absolute error of either component against the exact values):
/// - `f64`: at most `2^-52` (2.2e-16) for `|x| ≤ 2^20` (≈ 1.05e6 rad), and
///   2 ulp of the result where `|result| ≥ 2^-10`, or where `|x| ≤ 128` and
///   `|result| ≥ 2^-26`; `libm::sincos` beyond `2^20` (see
///   the `f64` kernel in this module and `tests/sin_cos_f64.rs`, which checks these bounds
///   against libm on a dense sweep);
/// - `f32`: at most `1e-7` for every finite `x` (measured `7.9e-8`; see
///   the `f32` kernel and the tests of this module).
///
/// NaN and ±∞ give `(NaN, NaN)`. Never panics.
///
/// ```
/// use hitl_formation::math::sin_cos;
///
/// let (s, c) = sin_cos(0.5_f32);
/// assert!((s - 0.5_f32.sin()).abs() <= 1e-7 && (c - 0.5_f32.cos()).abs() <= 1e-7);
/// ```
#[inline(always)]
pub fn sin_cos<T: Real>(x: T) -> (T, T) {
    x.sin_cos_kernel()
}

/// `[sin_cos(x_0), sin_cos(x_1), sin_cos(x_2)]`, the same bits, evaluated
/// together (the three angles of an arm's kinematics).
#[inline(always)]
pub fn sin_cos3<T: Real>(x: [T; 3]) -> [(T, T); 3] {
    T::sin_cos3_kernel(x)
}

/// `atan2(y, x)`: the angle (rad) of the point `(x, y)` from the `+x`
/// axis, in `[−π, π]`, with the signs of `y` and `x` choosing the quadrant.
///
/// Off the control path (the closed-form inverse kinematics): it is
/// nalgebra's `RealField::atan2`, that is `std`'s with the `std` feature
/// and `libm`'s `atan2`/`atan2f` without it. NaN in, NaN out; never panics.
///
/// ```
/// use hitl_formation::math::atan2;
///
/// assert_eq!(atan2(1.0_f64, 0.0), core::f64::consts::FRAC_PI_2);
/// assert_eq!(atan2(0.0_f32, -1.0), core::f32::consts::PI);
/// ```
#[inline]
pub fn atan2<T: Real>(y: T, x: T) -> T {
    y.atan2(x)
}

// f64.

/// `(sin x, cos x)` in `f64`: Cody–Waite reduction by `π/2` (85 bits of
/// `π/2`) and fdlibm's minimax kernels on `[−π/4, π/4]` for `|x| ≤ 2^20`
/// (≈ 1.05e6 rad); `libm::sincos` beyond and for ±∞ and NaN (which give
/// NaN). Branch bounded, no table, no allocation.
///
/// Maximum error for `|x| ≤ 2^20`, against `libm::sin`/`libm::cos`:
/// `2^-53` (1.1e-16) absolute; and 1 ulp of the result where
/// `|result| ≥ 2^-10`, or where `|x| ≤ 128` and `|result| ≥ 2^-26`.
/// Closer to a zero of `sin`/`cos` at large `|x|` only the absolute bound
/// holds (the reduction's `2^-85` relative error of `π/2`, times `k`,
/// shows in the last bits of a tiny result). libm's (musl's) `sin` and
/// `cos` are within 1 ulp of exact, so against the exact value: `2^-52`
/// absolute, 2 ulp in those regions.
#[inline(always)]
pub(super) fn sin_cos_f64(x: f64) -> (f64, f64) {
    // One unsigned compare tests TINY ≤ |x| ≤ MAX (the bits of
    // non-negative doubles are ordered like their values; NaN's are above
    // +∞'s).
    let bits = x.to_bits() & !(1 << 63);
    if bits.wrapping_sub(TINY.to_bits()) > SIN_COS_F64_MAX.to_bits() - TINY.to_bits() {
        return if bits < TINY.to_bits() {
            // sin x = x and cos x = 1 correctly rounded; keeps the sign of ±0.
            (x, 1.0)
        } else {
            libm::sincos(x)
        };
    }
    // x = k·π/2 + y, |y| ≤ π/4 (a hair more when x·2/π rounds across a
    // half-integer; the kernels hold there). `t`'s low mantissa bits hold k
    // in two's complement, so k mod 4 needs no float-to-int conversion.
    let t = x * core::f64::consts::FRAC_2_PI + TO_INT;
    let kf = t - TO_INT;
    let y = (x - kf * PIO2_1_F64) - kf * PIO2_1T_F64;
    let z = y * y;
    let ps = S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5]))));
    let pc = C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5]))));
    let s = y + (y * z) * ps;
    // 1 − z/2 with its rounding error recovered (fdlibm's __kernel_cos).
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + (z * z) * pc);
    match t.to_bits() & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// [`sin_cos_f64`] of three angles in four lanes (the last one repeated),
/// written lane by lane: the same operations in the same order per lane,
/// so the same bits, with the lanes independent of each other so that they
/// can be evaluated side by side. Any lane outside `TINY ≤ |x| ≤ MAX` (or
/// NaN) sends all three to the scalar function.
#[inline(always)]
pub(super) fn sin_cos3_f64(x3: [f64; 3]) -> [(f64, f64); 3] {
    let x = [x3[0], x3[1], x3[2], x3[2]];
    let out_of_range = |v: f64| {
        let b = v.to_bits() & !(1 << 63);
        b.wrapping_sub(TINY.to_bits()) > SIN_COS_F64_MAX.to_bits() - TINY.to_bits()
    };
    if out_of_range(x3[0]) | out_of_range(x3[1]) | out_of_range(x3[2]) {
        return x3.map(sin_cos_f64);
    }
    let lanes = |f: &dyn Fn(usize) -> f64| -> [f64; 4] { [f(0), f(1), f(2), f(3)] };
    let t = lanes(&|i| x[i] * core::f64::consts::FRAC_2_PI + TO_INT);
    let kf = lanes(&|i| t[i] - TO_INT);
    let y = lanes(&|i| (x[i] - kf[i] * PIO2_1_F64) - kf[i] * PIO2_1T_F64);
    let z = lanes(&|i| y[i] * y[i]);
    let ps = lanes(&|i| {
        let z = z[i];
        S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5]))))
    });
    let pc = lanes(&|i| {
        let z = z[i];
        C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5]))))
    });
    let s = lanes(&|i| y[i] + (y[i] * z[i]) * ps[i]);
    let c = lanes(&|i| {
        let hz = 0.5 * z[i];
        let w = 1.0 - hz;
        w + (((1.0 - w) - hz) + (z[i] * z[i]) * pc[i])
    });
    // Quadrant k = t's low bits: sin x = s·cos(kπ/2) + c·sin(kπ/2),
    // cos x = c·cos(kπ/2) − s·sin(kπ/2); the products by 0 and ±1 are
    // exact and s, c are nonzero, so these are the values of
    // `sin_cos_f64`'s `match`.
    const CS_K: [[f64; 2]; 4] = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
    let j = |i: usize| (t[i].to_bits() & 3) as usize;
    let ck = lanes(&|i| CS_K[j(i)][0]);
    let sk = lanes(&|i| CS_K[j(i)][1]);
    let so = lanes(&|i| s[i] * ck[i] + c[i] * sk[i]);
    let co = lanes(&|i| c[i] * ck[i] - s[i] * sk[i]);
    [(so[0], co[0]), (so[1], co[1]), (so[2], co[2])]
}

/// Largest `|x|` handled by [`sin_cos_f64`]'s own reduction: `k·PIO2_1_F64` is
/// exact for `|k| < 2^20`.
const SIN_COS_F64_MAX: f64 = 1_048_576.0;

/// Below `2^-27`, `x − x³/6` rounds to `x` and `1 − x²/2` to 1.
const TINY: f64 = 7.450_580_596_923_828e-9;

/// `round(y)` for `|y| < 2^51` by adding and subtracting `1.5·2^52`.
const TO_INT: f64 = 1.5 / f64::EPSILON;
/// `π/2` split for Cody–Waite: `PIO2_1_F64` is its first 33 bits (so `k·PIO2_1_F64`
/// is exact for `|k| < 2^20`), `PIO2_1T_F64 = π/2 − PIO2_1_F64` rounded: 85 bits in
/// all (fdlibm's `__rem_pio2` constants).
const PIO2_1_F64: f64 = f64::from_bits(0x3FF9_21FB_5440_0000); // 1.5707963267341256
const PIO2_1T_F64: f64 = f64::from_bits(0x3DD0_B461_1A62_6331); // 6.077100506506192e-11
/// fdlibm's `__kernel_sin` / `__kernel_cos` minimax coefficients on
/// `[−π/4, π/4]`: `sin y ≈ y + y³ S(y²)`, `cos y ≈ 1 − y²/2 + y⁴ C(y²)`
/// (bit patterns as published; the comments give the values).
const S: [f64; 6] = [
    f64::from_bits(0xBFC5_5555_5555_5549), // -0.16666666666666632
    f64::from_bits(0x3F81_1111_1110_F8A6), // 0.00833333333332249
    f64::from_bits(0xBF2A_01A0_19C1_61D5), // -0.0001984126982985795
    f64::from_bits(0x3EC7_1DE3_57B1_FE7D), // 2.7557313707070068e-6
    f64::from_bits(0xBE5A_E5E6_8A2B_9CEB), // -2.5050760253406863e-8
    f64::from_bits(0x3DE5_D93A_5ACF_D57C), // 1.58969099521155e-10
];
const C: [f64; 6] = [
    f64::from_bits(0x3FA5_5555_5555_554C), // 0.0416666666666666
    f64::from_bits(0xBF56_C16C_16C1_5177), // -0.001388888888887411
    f64::from_bits(0x3EFA_01A0_19CB_1590), // 2.480158728947673e-5
    f64::from_bits(0xBE92_7E4F_809C_52AD), // -2.7557314351390663e-7
    f64::from_bits(0x3E21_EE9E_BDB4_B1C4), // 2.087572321298175e-9
    f64::from_bits(0xBDA8_FAE9_BE88_38D4), // -1.1359647557788195e-11
];

// f32.

/// `(sin x, cos x)` in pure single precision: no `f64` arithmetic on any
/// path, so it runs on the Cortex-M4F's single-precision FPU.
///
/// # Method
///
/// 1. Range reduction by the nearest multiple of π/2:
///    `k = round(x · 2/π)`, `r = x − k·π/2` with π/2 split Cody–Waite
///    style into three `f32` pieces (`PIO2_1`, `PIO2_2` of 11
///    significant bits each, so `k · PIO2_1` and `k · PIO2_2` are exact
///    for `|k| < 2^13`, and a full-precision tail `PIO2_3`). Valid for
///    `|x| ≤` [`SIN_COS_F32_REDUCTION_MAX`] (= 8192 rad).
/// 2. Cephes' single-precision minimax polynomials on `[−π/4, π/4]`:
///    odd degree 7 for `sin r`, even degree 8 for `cos r`.
/// 3. Quadrant `k mod 4` selects and negates.
/// 4. For `|x| >` [`SIN_COS_F32_REDUCTION_MAX`] a Payne–Hanek reduction
///    in integer arithmetic (a 192-bit table of `2/π`, 32×32→64-bit
///    multiplies) gives the quadrant and `r` to within half an ulp for
///    every finite `f32`, then the same polynomials, in a separate cold
///    function.
///
/// # Accuracy (measured against `f64` `sin`/`cos` of the same input)
///
/// Maximum absolute error of either component, over 10^8 evenly spaced
/// points plus the 8 floats around every multiple of π/4:
/// - `|x| ≤ 4π` (the joint range): `7.8e-8` (1.3 ulp of 1.0);
/// - `|x| ≤ 8192` (the Cody–Waite range): `7.9e-8`;
/// - `|x| > 8192`: `7.9e-8` (every 97th `f32`, both signs).
///
/// The documented bound is `1e-7` for every finite `x`; the
/// `sin_cos_f32_error_bound` test asserts it on a 2·10^5-point sweep of
/// each range, `sin_cos_f32_huge_args` on random and hard-case arguments of
/// every binade up to `f32::MAX`, and the `#[ignore]`d `sin_cos_f32_dense`
/// tests on the 10^8-point sweep and every 97th `f32` above 8192
/// (`cargo test --release --lib -- --ignored sin_cos_f32_dense`).
///
/// NaN gives `(NaN, NaN)`, ±∞ gives `(NaN, NaN)`. It never panics and
/// links no `libm` code.
#[inline(always)]
pub(super) fn sin_cos_f32(x: f32) -> (f32, f32) {
    // `!(a <= b)` is also true for NaN, which takes the other path.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(abs_f32(x) <= SIN_COS_F32_REDUCTION_MAX) {
        return sin_cos_f32_large(x);
    }
    let kf = (x * core::f32::consts::FRAC_2_PI + SIN_COS_MAGIC_F32) - SIN_COS_MAGIC_F32;
    let q = kf as i32 as u32;
    let r = ((x - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3;
    kernel_f32(r, q)
}

/// [`sin_cos_f32`] of three angles, stage by stage (the three reductions,
/// then the three kernels): the same operations in the same order per
/// angle, so the same bits, with the three evaluations sharing the
/// reduction and polynomial constants. Any angle outside the Cody–Waite
/// range (or NaN) sends all three to the scalar function.
#[inline(always)]
pub(super) fn sin_cos3_f32(x: [f32; 3]) -> [(f32, f32); 3] {
    // `|v| ≤ MAX_ARG` on the bits with the sign shifted out (finite
    // non-negative floats order as their bits; NaN and ±∞ compare above).
    let lim = SIN_COS_F32_REDUCTION_MAX.to_bits() << 1;
    let out = |v: f32| v.to_bits() << 1 > lim;
    if out(x[0]) | out(x[1]) | out(x[2]) {
        return [
            sin_cos_f32_once(x[0]),
            sin_cos_f32_once(x[1]),
            sin_cos_f32_once(x[2]),
        ];
    }
    let k = |v: f32| (v * core::f32::consts::FRAC_2_PI + SIN_COS_MAGIC_F32) - SIN_COS_MAGIC_F32;
    let (k0, k1, k2) = (k(x[0]), k(x[1]), k(x[2]));
    let r = |v: f32, k: f32| ((v - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let (r0, r1, r2) = (r(x[0], k0), r(x[1], k1), r(x[2], k2));
    [
        kernel_f32(r0, k0 as i32 as u32),
        kernel_f32(r1, k1 as i32 as u32),
        kernel_f32(r2, k2 as i32 as u32),
    ]
}

/// Largest `|x|` (radians) for which [`sin_cos`] on `f32` uses its
/// Cody–Waite reduction; beyond it (and for non-finite input) it takes the
/// Payne–Hanek reduction (slower, as accurate).
pub const SIN_COS_F32_REDUCTION_MAX: f32 = 8192.0;

/// π/2 to 11 significant bits (`k · PIO2_1` is exact for `|k| < 2^13`).
const PIO2_1: f32 = 1.570_312_5; // = 1608 · 2^-10
/// Next 11 significant bits of π/2.
const PIO2_2: f32 = 4.837_513e-4; // = 2029 · 2^-22 exactly (bits 0x39fd_a000)
/// π/2 − PIO2_1 − PIO2_2, rounded to `f32` (residual −1.7e-15, so the
/// reduction error stays below 1e-11 for `|k| < 2^13`).
const PIO2_3: f32 = 7.549_79e-8; // bits 0x33a2_2169

/// [`sin_cos_f32`] out of line, for the rare angles outside the
/// Cody–Waite range.
#[cold]
#[inline(never)]
fn sin_cos_f32_once(x: f32) -> (f32, f32) {
    sin_cos_f32(x)
}

/// Round to nearest by the 1.5·2^23 trick (exact for |x·2/π| < 2^22).
const SIN_COS_MAGIC_F32: f32 = 12_582_912.0;

/// Cephes' single-precision `sinf`/`cosf` minimax polynomials on
/// `[−π/4, π/4]` at `r`, then the quadrant `q mod 4` selects and negates:
/// `(sin, cos)` of `r + q·π/2`.
#[inline(always)]
fn kernel_f32(r: f32, q: u32) -> (f32, f32) {
    let z = r * r;
    let s = ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * r + r;
    let c = ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0;
    match q & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// The bits of `2/π` after the binary point, 32 per word, most significant
/// first, behind one zero word (the bits at and before the binary point):
/// bit `i ≥ 1` of `2/π` is bit `i + 31` of the table, counting from the top
/// of word 0. 192 bits of `2/π`, enough for every finite `f32` (see
/// [`sin_cos_f32_large`]).
const TWO_OVER_PI_BITS: [u32; 7] = [
    0,
    0xA2F9_836E,
    0x4E44_1529,
    0xFC27_57D1,
    0xF534_DDC0,
    0xDB62_9599,
    0x3C43_9041,
];

/// `π/2 · 2^31`, rounded to nearest (`0xC90F_DAA2`, relative error
/// `4·10⁻¹¹`).
const PIO2_Q31: u64 = 0xC90F_DAA2;

/// `(sin x, cos x)` for `|x| > 8192` and non-finite `x` (NaN for those),
/// by a Payne–Hanek reduction in integer arithmetic.
///
/// With `|x| = m·2^e` (`m` the 24-bit significand), the bits of `2/π`
/// whose products with `m` are multiples of 4 cannot change `x·2/π mod 4`,
/// so only the 64-bit window `B` of `2/π` from the bit of weight `2^(1−e)`
/// on matters: `P = m·B mod 2^64` is `x·2/π mod 4` in fixed point with 62
/// fraction bits, too low by less than `m·2^-62 < 2^-38` (the bits of
/// `2/π` after the window). The nearest integer `k` of `P·2^-62` gives the
/// quadrant, the rest `f ∈ [−1/2, 1/2]` (quadrants) is normalised and
/// multiplied by `π/2` in 32-bit fixed point, then rounded once to `f32`:
/// the reduced argument `r = x − k·π/2` is within half an ulp of `r` plus
/// `2·10⁻⁹ |r| + 6·10⁻¹²` of the exact value, for every finite `f32`.
/// Then the same kernel as the fast path. No `f64`, no allocation, no
/// panic, no branch on the magnitude beyond the table offset.
#[inline(never)]
#[cold]
fn sin_cos_f32_large(x: f32) -> (f32, f32) {
    let bits = x.to_bits();
    let be = (bits >> 23) & 0xff;
    if be == 0xff {
        // ±∞ or NaN.
        return (f32::NAN, f32::NAN);
    }
    // |x| = m · 2^(be − 150), m < 2^24 (callers pass |x| > 8192, so be ≥
    // 140; the window below needs be ≥ 120).
    let m = u64::from((bits & 0x7f_ffff) | 0x80_0000);
    // The window starts at bit i = be − 151 of 2/π, table bit be − 120.
    let g0 = be.saturating_sub(120);
    let sh = g0 & 31;
    let w = ((g0 >> 5) as usize).min(TWO_OVER_PI_BITS.len() - 3);
    let t0 = u64::from(TWO_OVER_PI_BITS[w]);
    let t1 = u64::from(TWO_OVER_PI_BITS[w + 1]);
    let t2 = u64::from(TWO_OVER_PI_BITS[w + 2]);
    let hi = ((t0 << 32 | t1) << sh) >> 32;
    let lo = ((t1 << 32 | t2) << sh) >> 32;
    let p = m.wrapping_mul(hi << 32 | lo);
    // Nearest quadrant k (mod 4) and the rest f = P − k·2^62, |f| ≤ 2^61.
    let k = p.wrapping_add(1 << 61) >> 62;
    let f = p.wrapping_sub(k << 62) as i64;
    // r = f · 2^-62 · π/2: normalise |f|, multiply by π/2·2^31 (the product
    // of two 32-bit numbers whose top bits are set), round once to f32.
    let a = f.unsigned_abs();
    let lz = a.leading_zeros();
    let top = (a << (lz & 63)) >> 32;
    let prod = ((top * PIO2_Q31) >> 32) as u32;
    // |r| = prod·2^32 · 2^(32 − lz) · 2^-62 · 2^-31 = prod · 2^(−29 − lz):
    // lz ≥ 2, and a = 0 (lz = 64) gives r = 0.
    let scale = f32::from_bits((98u32.saturating_sub(lz)) << 23);
    let mut r = prod as f32 * scale;
    let mut q = k as u32;
    if f < 0 {
        r = -r;
    }
    if bits >> 31 != 0 {
        // sin(−x) = −sin x, cos(−x) = cos x: reduce −x = (−k)·π/2 + (−r).
        r = -r;
        q = q.wrapping_neg();
    }
    kernel_f32(r, q)
}

#[inline(always)]
fn abs_f32(x: f32) -> f32 {
    f32::from_bits(x.to_bits() & 0x7fff_ffff)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest absolute error of `sin_cos::<f32>` against `f64` over
    /// `n + 1` evenly spaced points of `[lo, hi]`, plus the points next to
    /// each multiple of π/4 in that range (quadrant edges).
    fn max_err_f32(lo: f64, hi: f64, n: u32) -> f64 {
        let check = err_f32;
        let mut worst = 0.0f64;
        for i in 0..=n {
            let x = lo + (hi - lo) * f64::from(i) / f64::from(n);
            worst = worst.max(check(x as f32));
        }
        let mut k = (lo / core::f64::consts::FRAC_PI_4).ceil();
        while k * core::f64::consts::FRAC_PI_4 <= hi {
            let x = (k * core::f64::consts::FRAC_PI_4) as f32;
            let mut y = x;
            for _ in 0..4 {
                worst = worst.max(check(y));
                y = f32::from_bits(y.to_bits() + 1);
            }
            y = x;
            for _ in 0..4 {
                worst = worst.max(check(y));
                y = f32::from_bits(y.to_bits().wrapping_sub(1));
            }
            k += 1.0;
        }
        worst
    }

    /// The bound stated on `impl Real for f32`.
    const F32_TRIG_BOUND: f64 = 1e-7;

    #[test]
    fn sin_cos_f32_error_bound() {
        let pi4 = 4.0 * core::f64::consts::PI;
        let joint = max_err_f32(-pi4, pi4, 200_000);
        assert!(joint <= F32_TRIG_BOUND, "joint range max error {joint:e}");
        let m = f64::from(SIN_COS_F32_REDUCTION_MAX);
        let full = max_err_f32(-m, m, 200_000);
        assert!(full <= F32_TRIG_BOUND, "full range max error {full:e}");
    }

    /// Denser sweep for the figures in the docs; run with
    /// `cargo test --release --lib -- --ignored --nocapture sin_cos_f32_dense`.
    #[test]
    #[ignore = "slow in debug; run in release"]
    fn sin_cos_f32_dense() {
        let pi4 = 4.0 * core::f64::consts::PI;
        let joint = max_err_f32(-pi4, pi4, 100_000_000);
        let m = f64::from(SIN_COS_F32_REDUCTION_MAX);
        let full = max_err_f32(-m, m, 100_000_000);
        std::println!("max abs error: |x| <= 4pi: {joint:e}; |x| <= {m}: {full:e}");
        assert!(joint <= F32_TRIG_BOUND && full <= F32_TRIG_BOUND);
    }

    /// Absolute error of `sin_cos::<f32>(x)` against `f64` `sin`/`cos`
    /// of the same (exactly converted) argument; std's `f64` trigonometry
    /// reduces huge arguments exactly and is within an ulp of `f64`.
    fn err_f32(x: f32) -> f64 {
        let (s, c) = sin_cos(x);
        let xd = f64::from(x);
        let es = (f64::from(s) - xd.sin()).abs();
        let ec = (f64::from(c) - xd.cos()).abs();
        es.max(ec)
    }

    /// For each binade of `|x| > 8192` (biased exponents 140 to 254), the
    /// `f32` closest to a multiple of `π/2` (found by an exhaustive search
    /// over the 2^23 significands of each binade with 94 fraction bits of
    /// `2/π`). The closest of all, `0x6f79be45` = 16367173·2^72, lies
    /// `1.6·10⁻⁹` from one.
    const HARD_F32: [u32; 115] = [
        0x460b_e628,
        0x468b_e628,
        0x474d_246f,
        0x47cd_246f,
        0x484d_246f,
        0x4882_665e,
        0x4902_665e,
        0x4982_665e,
        0x4a25_62ae,
        0x4aa5_62ae,
        0x4b25_62ae,
        0x4bf3_b47b,
        0x4c23_32e9,
        0x4ca3_32e9,
        0x4d23_32e9,
        0x4d84_7661,
        0x4e13_d4a5,
        0x4e93_d4a5,
        0x4f0f_fd14,
        0x4fdb_d32f,
        0x507f_d274,
        0x50a3_e87f,
        0x5123_e87f,
        0x51a3_e87f,
        0x5223_e87f,
        0x52a3_e87f,
        0x5323_e87f,
        0x53b1_46a6,
        0x5431_46a6,
        0x54b1_46a6,
        0x5531_46a6,
        0x55b1_46a6,
        0x5678_7577,
        0x56f8_7577,
        0x5778_7577,
        0x57b8_2989,
        0x5838_2989,
        0x58dc_36c9,
        0x596e_3d69,
        0x59f7_40b9,
        0x5a7b_c261,
        0x5afe_0335,
        0x5b7f_239f,
        0x5bff_b3d4,
        0x5c07_bcd0,
        0x5c87_bcd0,
        0x5d07_bcd0,
        0x5d87_bcd0,
        0x5e07_bcd0,
        0x5e87_bcd0,
        0x5f07_bcd0,
        0x5fe4_112c,
        0x6064_112c,
        0x60ab_0ce1,
        0x617c_556b,
        0x61d3_b126,
        0x6253_b126,
        0x62ec_1b4a,
        0x636c_1b4a,
        0x63e6_00c1,
        0x642e_0733,
        0x64ae_0733,
        0x652e_0733,
        0x6589_8498,
        0x6609_8498,
        0x6689_8498,
        0x6709_8498,
        0x6789_8498,
        0x6809_8498,
        0x6889_8498,
        0x6946_e3bb,
        0x69c6_e3bb,
        0x6a19_76f1,
        0x6a99_76f1,
        0x6b19_76f1,
        0x6b99_76f1,
        0x6c55_da58,
        0x6cd5_da58,
        0x6d20_63c2,
        0x6d85_a877,
        0x6e05_a877,
        0x6e85_a877,
        0x6f79_be45,
        0x6ff9_be45,
        0x7079_be45,
        0x70f9_be45,
        0x7179_be45,
        0x71f9_be45,
        0x723f_a09a,
        0x72bf_a09a,
        0x733f_a09a,
        0x73e6_1c18,
        0x7452_de59,
        0x74d2_de59,
        0x756f_a1dc,
        0x7594_9471,
        0x7650_7ce8,
        0x76a4_26eb,
        0x7758_4625,
        0x77d8_4625,
        0x7858_4625,
        0x78a8_b883,
        0x7940_7f54,
        0x79c0_7f54,
        0x7a10_5f7f,
        0x7afc_cbab,
        0x7b16_75c0,
        0x7b96_75c0,
        0x7c6c_3305,
        0x7cff_01bd,
        0x7d7f_01bd,
        0x7dff_01bd,
        0x7e7f_01bd,
        0x7ebd_cda0,
        0x7f3d_cda0,
    ];

    #[test]
    fn sin_cos_f32_huge_args() {
        let mut worst = 0.0f64;
        let mut check = |x: f32| {
            let e = err_f32(x);
            assert!(e <= F32_TRIG_BOUND, "sin_cos({x:e}): error {e:e}");
            worst = worst.max(e);
        };
        // The hardest reductions of every binade, their neighbours, both signs.
        for &b in &HARD_F32 {
            for d in 0..=6u32 {
                let bits = b - 3 + d;
                check(f32::from_bits(bits));
                check(-f32::from_bits(bits));
            }
        }
        // The hard cases really are hard: sin or cos is tiny there.
        let x = f32::from_bits(0x6f79_be45);
        let (s, c) = sin_cos(x);
        assert!(s.abs().min(c.abs()) < 2e-9, "({s:e}, {c:e})");
        // Random bit patterns over every binade above 8192, both signs.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let be = 140 + (state >> 40) as u32 % 115;
            let bits = (be << 23) | (state as u32 & 0x807f_ffff);
            check(f32::from_bits(bits));
        }
        // Contiguous runs of floats: just above the Cody–Waite range, near
        // 2^24 (where the integer part of x ends), 1e20 and f32::MAX.
        let m = SIN_COS_F32_REDUCTION_MAX.to_bits();
        for start in [
            m + 1,
            0x4b7f_c000,
            0x60ad_78ec - 2000,
            f32::MAX.to_bits() - 20_000,
        ] {
            for bits in start..start + 20_000 {
                check(f32::from_bits(bits));
            }
        }
        // Powers of two up to 2^127 (exact multiples of the table's words).
        for e in 14..128 {
            check(2f32.powi(e));
            check(-(2f32.powi(e)));
        }
        assert!(worst > 0.0);
    }

    /// Every 97th `f32` above 8192 (2.2·10^7 of them): run with
    /// `cargo test --release --lib -- --ignored --nocapture sin_cos_f32_dense`.
    #[test]
    #[ignore = "slow in debug; run in release"]
    fn sin_cos_f32_dense_huge() {
        let mut worst = 0.0f64;
        let mut bits = SIN_COS_F32_REDUCTION_MAX.to_bits() + 1;
        while bits < f32::INFINITY.to_bits() {
            worst = worst.max(err_f32(f32::from_bits(bits)));
            worst = worst.max(err_f32(-f32::from_bits(bits)));
            bits += 97;
        }
        std::println!("max abs error, every 97th f32 above 8192: {worst:e}");
        assert!(worst <= F32_TRIG_BOUND);
    }

    #[test]
    fn sin_cos_f32_non_finite() {
        let (s, c) = sin_cos(f32::NAN);
        assert!(s.is_nan() && c.is_nan());
        for x in [f32::INFINITY, f32::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan());
        }
        // Zero is exact (the sign of sin(-0) is not kept).
        assert_eq!(sin_cos(0.0f32), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0f32), (0.0, 1.0));
        // On both sides of the edge of the Cody–Waite range.
        let m = SIN_COS_F32_REDUCTION_MAX;
        let above = f32::from_bits(m.to_bits() + 1);
        for x in [
            m,
            -m,
            f32::from_bits(m.to_bits() - 1),
            above,
            -above,
            f32::MAX,
        ] {
            assert!(err_f32(x) <= F32_TRIG_BOUND, "{x:e}");
        }
    }
}
