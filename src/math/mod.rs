//! The scalar abstraction: [`Real`], implemented for `f32` and `f64`.
//!
//! Every type in the crate is generic over `T: Real`. Firmware on a
//! Cortex-M4F uses `f32` (the FPU is single precision); desktop simulation
//! and benchmarks use `f64`.
//!
//! [`Real`] adds to nalgebra's [`RealField`] the few things a control
//! library needs and `RealField` does not give in a `no_std`-friendly form:
//! lossless-enough conversion from `f64` literals, finiteness checks, and a
//! single entry point for the sine/cosine pair that the arm kinematics call
//! ([`Real::sin_cos_fast`]), so the `f32` implementation can be swapped for a
//! single-precision polynomial without touching the callers.

use nalgebra::RealField;

mod finite;

pub use finite::{FiniteCheck, all_finite};

/// A real scalar type usable on the control path: `f32` or `f64`.
///
/// All methods are total: they never panic, whatever the input (NaN and
/// infinities propagate as IEEE 754 says).
pub trait Real: RealField + Copy + Default + core::fmt::Debug + core::fmt::Display {
    /// Machine epsilon of the type (`2^-23` for `f32`, `2^-52` for `f64`).
    const EPSILON: Self;
    /// A default relative tolerance for numerical rank decisions (singular
    /// values below `RANK_TOL · σ_max` count as zero): `1e-4` for `f32`,
    /// `1e-9` for `f64`.
    const RANK_TOL: Self;
    /// The smallest positive normal value (`≈ 1.2·10⁻³⁸` for `f32`,
    /// `≈ 2.2·10⁻³⁰⁸` for `f64`): below it, values are subnormal and lose
    /// relative precision.
    const MIN_POSITIVE: Self;

    /// Converts an `f64` to this type (rounding to nearest for `f32`).
    fn of_f64(x: f64) -> Self;
    /// Converts this value to `f64` (exact for both types).
    fn as_f64(self) -> f64;
    /// `true` when the value is neither NaN nor ±∞.
    fn finite(self) -> bool;
    /// Returns `(sin x, cos x)` for `x` in radians.
    ///
    /// This is the trigonometry the arm kinematics use. For `f64` it is a
    /// polynomial evaluation within `2^-52` absolute of the exact values for
    /// `|x| ≤ 2^20`, and `libm::sincos` beyond (see the `f64`
    /// implementation). For `f32` it is a single-precision evaluation within
    /// `1e-7` absolute of the exact values for every finite `x` (see the
    /// `f32` implementation); it never calls `f64` code, so it is cheap on an
    /// FPU that only does single precision. NaN and ±∞ give `(NaN, NaN)`.
    fn sin_cos_fast(self) -> (Self, Self);
    /// `√x`, for the control path.
    ///
    /// For `f64` it is `libm::sqrt` (correctly rounded). For `f32` it is a
    /// single-precision evaluation within 1 ulp of the correctly rounded
    /// result for every positive `x`, subnormals included (tested), with
    /// IEEE results for ±0, +∞, negatives and NaN; no `libm`: `libm`'s
    /// `sqrtf` is a bit-by-bit software loop (62 instructions per call on a
    /// Cortex-M4F under `scripts/count-m4.sh`: `no_std` stable Rust cannot
    /// reach the FPU's `vsqrt` without `unsafe`), this is 35. The crate's
    /// own square roots all go through it.
    fn sqrt_fast(self) -> Self;
    /// `[(sin x_i, cos x_i)]` of three angles: exactly
    /// `[x_0.sin_cos_fast(), x_1.sin_cos_fast(), x_2.sin_cos_fast()]` (same
    /// bits), evaluated together where that is cheaper: for `f64`, the
    /// lanes of one kernel, which LLVM packs into SSE2 registers; for
    /// `f32`, stage by stage in one basic block, so that the Cortex-M4F
    /// loads each polynomial constant once for the three.
    #[inline(always)]
    fn sin_cos3(x: [Self; 3]) -> [(Self, Self); 3] {
        [
            x[0].sin_cos_fast(),
            x[1].sin_cos_fast(),
            x[2].sin_cos_fast(),
        ]
    }
}

impl Real for f64 {
    const EPSILON: Self = f64::EPSILON;
    const RANK_TOL: Self = 1e-9;
    const MIN_POSITIVE: Self = f64::MIN_POSITIVE;

    #[inline]
    fn of_f64(x: f64) -> Self {
        x
    }
    #[inline]
    fn as_f64(self) -> f64 {
        self
    }
    #[inline]
    fn finite(self) -> bool {
        self.is_finite()
    }
    /// Cody–Waite reduction by `π/2` (85 bits of `π/2`) and fdlibm's
    /// minimax kernels on `[−π/4, π/4]` for `|x| ≤ 2^20` (≈ 1.05e6 rad);
    /// `libm::sincos` beyond and for ±∞ and NaN (which give NaN). Branch
    /// bounded, no table, no allocation.
    ///
    /// Maximum error for `|x| ≤ 2^20`, against `libm::sin`/`libm::cos`:
    /// `2^-53` (1.1e-16) absolute; and 1 ulp of the result where
    /// `|result| ≥ 2^-10`, or where `|x| ≤ 128` and `|result| ≥ 2^-26`.
    /// Closer to a zero of `sin`/`cos` at large `|x|` only the absolute bound
    /// holds (the reduction's `2^-85` relative error of `π/2`, times `k`,
    /// shows in the last bits of a tiny result). libm's (musl's) `sin` and
    /// `cos` are within 1 ulp of exact, so against the exact value: `2^-52`
    /// absolute, 2 ulp in those regions. `tests/sin_cos_f64.rs` checks these
    /// bounds against libm on a dense sweep.
    #[inline(always)]
    fn sin_cos_fast(self) -> (Self, Self) {
        sin_cos_f64(self)
    }
    #[inline]
    fn sqrt_fast(self) -> Self {
        libm::sqrt(self)
    }
    #[inline(always)]
    fn sin_cos3(x: [Self; 3]) -> [(Self, Self); 3] {
        sin_cos3_f64(x)
    }
}

/// [`sin_cos_f64`] of three angles in four lanes (the last one repeated),
/// written lane-wise so that LLVM evaluates it on packed doubles: the same
/// operations in the same order per lane, so the same bits. Any lane outside
/// `TINY ≤ |x| ≤ MAX` (or NaN) sends all three to the scalar function.
#[inline(always)]
fn sin_cos3_f64(x3: [f64; 3]) -> [(f64, f64); 3] {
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

/// `(sin x, cos x)` in `f64`, see [`Real::sin_cos_fast`] for `f64`.
/// Always inlined: the three calls of an arm's FK+J then share registers
/// and constants instead of paying call overhead each.
#[inline(always)]
fn sin_cos_f64(x: f64) -> (f64, f64) {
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

impl Real for f32 {
    const EPSILON: Self = f32::EPSILON;
    const RANK_TOL: Self = 1e-4;
    const MIN_POSITIVE: Self = f32::MIN_POSITIVE;

    #[inline]
    fn of_f64(x: f64) -> Self {
        x as f32
    }
    #[inline]
    fn as_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline]
    fn finite(self) -> bool {
        self.is_finite()
    }
    /// Pure single-precision `(sin x, cos x)`: no `f64` arithmetic on any
    /// path, so it runs on the Cortex-M4F's single-precision FPU.
    ///
    /// # Method
    ///
    /// 1. Range reduction by the nearest multiple of π/2:
    ///    `k = round(x · 2/π)`, `r = x − k·π/2` with π/2 split Cody–Waite
    ///    style into three `f32` pieces (`PIO2_1`, `PIO2_2` of 11
    ///    significant bits each, so `k · PIO2_1` and `k · PIO2_2` are exact
    ///    for `|k| < 2^13`, and a full-precision tail `PIO2_3`). Valid for
    ///    `|x| ≤` [`SIN_COS_FAST_F32_MAX_ARG`] (= 8192 rad).
    /// 2. Cephes' single-precision minimax polynomials on `[−π/4, π/4]`:
    ///    odd degree 7 for `sin r`, even degree 8 for `cos r`.
    /// 3. Quadrant `k mod 4` selects and negates.
    /// 4. For `|x| >` [`SIN_COS_FAST_F32_MAX_ARG`] a Payne–Hanek reduction
    ///    in integer arithmetic (a 192-bit table of `2/π`, 32×32→64-bit
    ///    multiplies) gives the quadrant and `r` to within half an ulp for
    ///    every finite `f32`, then the same polynomials. Out of the way of
    ///    the fast path (a separate, cold function).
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
    /// `sin_cos_fast_f32_error_bound` test asserts it on a 2·10^5-point
    /// sweep of each range, `sin_cos_fast_f32_large` on random and
    /// hard-case arguments of every binade up to `f32::MAX`, and the
    /// `#[ignore]`d `sin_cos_fast_f32_dense` test on the 10^8-point sweep
    /// and every 97th `f32` above 8192
    /// (`cargo test --release --lib -- --ignored sin_cos_fast_f32_dense`).
    ///
    /// NaN gives `(NaN, NaN)`, ±∞ gives `(NaN, NaN)`. It never panics and
    /// links no `libm` code.
    #[inline]
    fn sin_cos_fast(self) -> (Self, Self) {
        sin_cos_f32(self)
    }
    #[inline]
    fn sqrt_fast(self) -> Self {
        sqrt_f32(self)
    }
    #[inline(always)]
    fn sin_cos3(x: [Self; 3]) -> [(Self, Self); 3] {
        sin_cos3_f32(x)
    }
}

/// [`sin_cos_f32`] of three angles, stage by stage (the three reductions,
/// then the three kernels): the same operations in the same order per
/// angle, so the same bits, but one basic block, so each constant is
/// loaded once for the three (on the Cortex-M4F, 18 fewer literal loads).
/// Any angle outside the Cody–Waite range (or NaN) sends all three to the
/// scalar function.
#[inline(always)]
fn sin_cos3_f32(x: [f32; 3]) -> [(f32, f32); 3] {
    // `|v| ≤ MAX_ARG` by the bits (NaN and ±∞ compare above it): one
    // integer compare per angle, chained, instead of three FP compares.
    let lim = SIN_COS_FAST_F32_MAX_ARG.to_bits() << 1;
    let out = |v: f32| v.to_bits() << 1 > lim;
    if out(x[0]) | out(x[1]) | out(x[2]) {
        // Three calls returning in registers (not one returning an array
        // through the stack: no stack frame for the caller's fast path).
        return [
            sin_cos_f32_once(x[0]),
            sin_cos_f32_once(x[1]),
            sin_cos_f32_once(x[2]),
        ];
    }
    // Written out, not `map`: an array `map` over a closure is not always
    // inlined.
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

/// Largest `|x|` (radians) for which [`Real::sin_cos_fast`] on `f32` uses its
/// Cody–Waite reduction; beyond it (and for non-finite input) it takes the
/// Payne–Hanek reduction (slower, as accurate).
pub const SIN_COS_FAST_F32_MAX_ARG: f32 = 8192.0;

/// π/2 to 11 significant bits (`k · PIO2_1` is exact for `|k| < 2^13`).
const PIO2_1: f32 = 1.570_312_5; // = 1608 · 2^-10
/// Next 11 significant bits of π/2.
const PIO2_2: f32 = 4.837_513e-4; // = 2029 · 2^-22 exactly (bits 0x39fd_a000)
/// π/2 − PIO2_1 − PIO2_2, rounded to `f32` (residual −1.7e-15, so the
/// reduction error stays below 1e-11 for `|k| < 2^13`).
const PIO2_3: f32 = 7.549_79e-8; // bits 0x33a2_2169

/// [`sin_cos_f32`], not inlined.
#[cold]
#[inline(never)]
fn sin_cos_f32_once(x: f32) -> (f32, f32) {
    sin_cos_f32(x)
}

/// Round to nearest by the 1.5·2^23 trick (exact for |x·2/π| < 2^22).
const SIN_COS_MAGIC_F32: f32 = 12_582_912.0;

#[inline(always)]
fn sin_cos_f32(x: f32) -> (f32, f32) {
    // `!(a <= b)` is also true for NaN, which takes the other path.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(abs_f32(x) <= SIN_COS_FAST_F32_MAX_ARG) {
        return sin_cos_f32_large(x);
    }
    let kf = (x * core::f32::consts::FRAC_2_PI + SIN_COS_MAGIC_F32) - SIN_COS_MAGIC_F32;
    let q = kf as i32 as u32;
    let r = ((x - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3;
    kernel_f32(r, q)
}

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

/// `√x` in single precision: a bit-level estimate of `1/√x` (relative
/// error ≤ 3.5·10⁻²), two Newton steps for `1/√x` (≤ 1.8·10⁻³, then
/// ≤ 5·10⁻⁶), then one
/// Heron step `(s + x/s)/2` for `√x` (error `≈ ε²/2` plus the rounding of
/// its three operations: within 1 ulp). Normal positive `x` directly; the
/// rest in [`sqrt_f32_special`], without `libm`.
#[inline(never)]
fn sqrt_f32(x: f32) -> f32 {
    // `MIN_POSITIVE ≤ x ≤ MAX` on the bits (an integer compare; positive
    // floats order as their bits, and negatives, ±∞ and NaN fall outside):
    // the rest takes the special path.
    const LO: u32 = f32::MIN_POSITIVE.to_bits();
    const HI: u32 = f32::MAX.to_bits();
    if x.to_bits().wrapping_sub(LO) > HI - LO {
        return sqrt_f32_special(x);
    }
    sqrt_f32_normal(x)
}

/// [`sqrt_f32`] for zero, subnormals, negatives, ±∞ and NaN, as IEEE 754
/// says: `√±0 = ±0`, `√+∞ = +∞`, NaN for NaN and for `x < 0`; a subnormal
/// is scaled by `2^24` (exactly, into the normals) and the root by `2^-12`
/// (exactly), so it is as accurate as a normal.
#[cold]
#[inline(never)]
fn sqrt_f32_special(x: f32) -> f32 {
    if x == 0.0 || x == f32::INFINITY {
        x
    } else if x > 0.0 {
        sqrt_f32_normal(x * 16_777_216.0) * (1.0 / 4096.0)
    } else {
        // Negative (including −∞) or NaN.
        f32::NAN
    }
}

/// The normal-range evaluation of [`sqrt_f32`].
#[inline(always)]
fn sqrt_f32_normal(x: f32) -> f32 {
    let y = f32::from_bits(0x5f37_5a86 - (x.to_bits() >> 1));
    // `(x y) y`, not `(x/2) y²`: `x/2` is subnormal at the bottom binade.
    let y = y * (1.5 - 0.5 * (x * y) * y);
    let y = y * (1.5 - 0.5 * (x * y) * y);
    let s = x * y;
    0.5 * (s + x / s)
}

#[inline(always)]
fn abs_f32(x: f32) -> f32 {
    f32::from_bits(x.to_bits() & 0x7fff_ffff)
}

/// Euclidean norm `|v|` without underflow or overflow of the squares: the
/// plain `√(Σ v_i²)` when `Σ v_i²` is normal and finite, else the same of
/// `v / max|v_i|` times `max|v_i|` (so a vector of `10⁻³⁰`-sized entries in
/// `f32` keeps its length instead of giving 0). NaN for NaN entries, `+∞`
/// for infinite ones.
pub(crate) fn norm<T: Real, const D: usize>(v: &nalgebra::SVector<T, D>) -> T {
    let n = v.norm_squared().sqrt_fast();
    if n.finite() && n * n >= T::MIN_POSITIVE {
        return n;
    }
    let m = v.amax();
    if m == T::zero() || !m.finite() {
        return n;
    }
    (v / m).norm_squared().sqrt_fast() * m
}

/// Shorthand for [`Real::of_f64`], used for literals in generic code.
#[inline]
pub(crate) fn c<T: Real>(x: f64) -> T {
    T::of_f64(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roundtrip<T: Real>() {
        assert_eq!(T::of_f64(0.5).as_f64(), 0.5);
        assert!(T::of_f64(1.0).finite());
        assert!(!T::of_f64(f64::NAN).finite());
        assert!(!T::of_f64(f64::INFINITY).finite());
        let (s, co) = T::of_f64(0.3).sin_cos_fast();
        assert!((s.as_f64() - 0.3f64.sin()).abs() < 1e-6);
        assert!((co.as_f64() - 0.3f64.cos()).abs() < 1e-6);
        assert!(T::RANK_TOL > T::EPSILON);
    }

    #[test]
    fn f32_basics() {
        roundtrip::<f32>();
    }

    #[test]
    fn f64_basics() {
        roundtrip::<f64>();
    }

    /// Largest absolute error of `f32::sin_cos_fast` against `f64` over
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
    fn sin_cos_fast_f32_error_bound() {
        let pi4 = 4.0 * core::f64::consts::PI;
        let joint = max_err_f32(-pi4, pi4, 200_000);
        assert!(joint <= F32_TRIG_BOUND, "joint range max error {joint:e}");
        let m = f64::from(SIN_COS_FAST_F32_MAX_ARG);
        let full = max_err_f32(-m, m, 200_000);
        assert!(full <= F32_TRIG_BOUND, "full range max error {full:e}");
    }

    /// Denser sweep for the figures in the docs; run with
    /// `cargo test --release --lib -- --ignored --nocapture sin_cos_fast_f32_dense`.
    #[test]
    #[ignore = "slow in debug; run in release"]
    fn sin_cos_fast_f32_dense() {
        let pi4 = 4.0 * core::f64::consts::PI;
        let joint = max_err_f32(-pi4, pi4, 100_000_000);
        let m = f64::from(SIN_COS_FAST_F32_MAX_ARG);
        let full = max_err_f32(-m, m, 100_000_000);
        std::println!("max abs error: |x| <= 4pi: {joint:e}; |x| <= {m}: {full:e}");
        assert!(joint <= F32_TRIG_BOUND && full <= F32_TRIG_BOUND);
    }

    /// `sqrt_fast` for `f32` is within 1 ulp of the correctly rounded
    /// square root over every binade, and exact on the fallbacks.
    #[test]
    fn sqrt_fast_f32_within_one_ulp() {
        let check = |x: f32| {
            let got = x.sqrt_fast();
            let want = f64::from(x).sqrt() as f32; // correctly rounded
            let ulps = (got.to_bits() as i64 - want.to_bits() as i64).abs();
            assert!(ulps <= 1, "sqrt_fast({x:e}) = {got:e}, want {want:e}");
        };
        // Every 4099th bit pattern over the positive normals (~500k values,
        // all binades and mantissa regions), plus each binade's ends.
        let (lo, hi) = (f32::MIN_POSITIVE.to_bits(), f32::MAX.to_bits());
        let mut b = lo;
        while b <= hi {
            check(f32::from_bits(b));
            b += 4099;
        }
        for e in 1u32..255 {
            for m in [0u32, 1, 0x3f_ffff, 0x40_0000, 0x7f_fffe, 0x7f_ffff] {
                check(f32::from_bits((e << 23) | m));
            }
        }
        for x in [1.0f32, 4.0, 9.0, 0.25, 2.0, 1e-3, 0.0243, 3.0e38] {
            check(x);
        }
        // Subnormals: every 97th pattern, and the ends.
        let mut b = 1u32;
        while b < f32::MIN_POSITIVE.to_bits() {
            check(f32::from_bits(b));
            b += 97;
        }
        check(f32::from_bits(1));
        check(f32::from_bits(f32::MIN_POSITIVE.to_bits() - 1));
        // IEEE specials.
        assert_eq!(0.0f32.sqrt_fast().to_bits(), 0.0f32.to_bits());
        assert_eq!((-0.0f32).sqrt_fast().to_bits(), (-0.0f32).to_bits());
        assert_eq!(f32::INFINITY.sqrt_fast(), f32::INFINITY);
        for x in [-1.0f32, -1e-40, f32::NEG_INFINITY, f32::NAN] {
            assert!(x.sqrt_fast().is_nan(), "{x}");
        }
        assert_eq!(2.0f64.sqrt_fast(), 2.0f64.sqrt());
    }

    /// Absolute error of `f32::sin_cos_fast(x)` against `f64` `sin`/`cos`
    /// of the same (exactly converted) argument; std's `f64` trigonometry
    /// reduces huge arguments exactly and is within an ulp of `f64`.
    fn err_f32(x: f32) -> f64 {
        let (s, c) = x.sin_cos_fast();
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
    fn sin_cos_fast_f32_large() {
        let mut worst = 0.0f64;
        let mut check = |x: f32| {
            let e = err_f32(x);
            assert!(e <= F32_TRIG_BOUND, "sin_cos_fast({x:e}): error {e:e}");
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
        let (s, c) = x.sin_cos_fast();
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
        let m = SIN_COS_FAST_F32_MAX_ARG.to_bits();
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
    /// `cargo test --release --lib -- --ignored --nocapture sin_cos_fast_f32_dense`.
    #[test]
    #[ignore = "slow in debug; run in release"]
    fn sin_cos_fast_f32_dense_large() {
        let mut worst = 0.0f64;
        let mut bits = SIN_COS_FAST_F32_MAX_ARG.to_bits() + 1;
        while bits < f32::INFINITY.to_bits() {
            worst = worst.max(err_f32(f32::from_bits(bits)));
            worst = worst.max(err_f32(-f32::from_bits(bits)));
            bits += 97;
        }
        std::println!("max abs error, every 97th f32 above 8192: {worst:e}");
        assert!(worst <= F32_TRIG_BOUND);
    }

    #[test]
    fn sin_cos_fast_f32_non_finite() {
        let (s, c) = f32::NAN.sin_cos_fast();
        assert!(s.is_nan() && c.is_nan());
        for x in [f32::INFINITY, f32::NEG_INFINITY] {
            let (s, c) = x.sin_cos_fast();
            assert!(s.is_nan() && c.is_nan());
        }
        // Zero is exact (the sign of sin(-0) is not kept).
        assert_eq!(0.0f32.sin_cos_fast(), (0.0, 1.0));
        assert_eq!((-0.0f32).sin_cos_fast(), (0.0, 1.0));
        // On both sides of the edge of the Cody–Waite range.
        let m = SIN_COS_FAST_F32_MAX_ARG;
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
