//! Square root: [`sqrt`], with a stated accuracy per scalar type.

use super::Real;

/// `√x`: every square root of the crate goes through it.
///
/// Accuracy: for `f64`, `libm::sqrt` (correctly rounded); for `f32`, within
/// 1 ulp of the correctly rounded result for every positive `x`,
/// subnormals included (tested), by a single-precision evaluation without
/// `libm` (Newton steps from a bit-level estimate). IEEE 754 results for
/// ±0 (`±0`), `+∞` (`+∞`), negatives and NaN (NaN). Never panics.
///
/// ```
/// use hitl_formation::math::sqrt;
///
/// assert_eq!(sqrt(2.25_f32), 1.5);
/// assert_eq!(sqrt(2.0_f64), 2.0_f64.sqrt());
/// assert!(sqrt(-1.0_f32).is_nan());
/// ```
#[inline(always)]
pub fn sqrt<T: Real>(x: T) -> T {
    x.sqrt_kernel()
}

/// `√x` in single precision: a bit-level estimate of `1/√x` (relative
/// error ≤ 3.5·10⁻²), two Newton steps for `1/√x` (≤ 1.8·10⁻³, then
/// ≤ 5·10⁻⁶), then one Heron step `(s + x/s)/2` for `√x` (error `≈ ε²/2`
/// plus the rounding of its three operations: within 1 ulp). Normal
/// positive `x` directly; the rest in [`sqrt_f32_special`].
///
/// Not `libm`'s `sqrtf`, which is a bit-by-bit software loop: without
/// `unsafe`, `no_std` stable Rust cannot reach the FPU's square-root
/// instruction, and a few Newton steps are much shorter than the loop.
#[inline(never)]
pub(super) fn sqrt_f32(x: f32) -> f32 {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `sqrt` for `f32` is within 1 ulp of the correctly rounded
    /// square root over every binade, and exact on the fallbacks.
    #[test]
    fn sqrt_f32_within_one_ulp() {
        let check = |x: f32| {
            let got = sqrt(x);
            let want = f64::from(x).sqrt() as f32; // correctly rounded
            let ulps = (got.to_bits() as i64 - want.to_bits() as i64).abs();
            assert!(ulps <= 1, "sqrt({x:e}) = {got:e}, want {want:e}");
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
        assert_eq!(sqrt(0.0f32).to_bits(), 0.0f32.to_bits());
        assert_eq!(sqrt(-0.0f32).to_bits(), (-0.0f32).to_bits());
        assert_eq!(sqrt(f32::INFINITY), f32::INFINITY);
        for x in [-1.0f32, -1e-40, f32::NEG_INFINITY, f32::NAN] {
            assert!(sqrt(x).is_nan(), "{x}");
        }
        assert_eq!(sqrt(2.0f64), 2.0f64.sqrt());
    }
}
