//! The `f64` `math::sin_cos` against libm: the error bounds its doc
//! states, on a dense sweep (runs in well under a second in debug).

use core::f64::consts::FRAC_PI_2;

use hitl_formation::math::{sin_cos, sin_cos3};

/// The spacing of doubles at `|v|` (the ulp of the result).
fn ulp(v: f64) -> f64 {
    let a = v.abs();
    if a == 0.0 {
        f64::from_bits(1)
    } else {
        f64::from_bits(a.to_bits() + 1) - a
    }
}

/// Checks one argument; returns the largest error in ulps where the doc
/// promises 1 ulp (0 elsewhere).
fn check(x: f64) -> f64 {
    let (s, c) = sin_cos(x);
    let (ls, lc) = libm::sincos(x);
    let mut worst = 0.0f64;
    for (v, l, name) in [(s, ls, "sin"), (c, lc, "cos")] {
        let d = (v - l).abs();
        assert!(
            d <= 2f64.powi(-53),
            "{name}({x:e}) = {v:e}, libm {l:e}: {d:e}"
        );
        let tight = l.abs() >= 2f64.powi(-10) || (x.abs() <= 128.0 && l.abs() >= 2f64.powi(-26));
        if tight {
            let u = d / ulp(l);
            assert!(u <= 1.0, "{name}({x:e}) = {v:e}, libm {l:e}: {u} ulp");
            worst = worst.max(u);
        }
    }
    worst
}

/// A small deterministic generator (xorshift64) for uniform `[0, 1)`.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn within_stated_bounds_of_libm() {
    // Dense over the joint-angle range and a little beyond.
    let n = 200_000;
    for i in 0..=n {
        check(-8.0 * FRAC_PI_2 * (1.0 - 2.0 * f64::from(i) / f64::from(n)));
    }
    // Random over the whole fast range.
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for _ in 0..50_000 {
        check((rng.next() * 2.0 - 1.0) * 1_048_576.0);
    }
    // Neighbours of k·π/2 (the hardest reductions), k up to 2^20.
    let mut k = 1.0f64;
    while k < 1_048_576.0 {
        let mut x = k * FRAC_PI_2;
        for _ in 0..20 {
            check(x);
            check(-x);
            check(x + x * f64::EPSILON * 64.0);
            x = f64::from_bits(x.to_bits() + 1);
        }
        k = (k * 1.3).ceil();
    }
    // Tiny and subnormal arguments: sin x = x, cos x = 1.
    for e in (-1074..-20).step_by(7) {
        check(2f64.powi(e));
        check(-(2f64.powi(e)));
    }
}

#[test]
fn special_values_and_libm_fallback() {
    // Signed zero kept.
    let (s, c) = sin_cos(-0.0f64);
    assert!(s == 0.0 && s.is_sign_negative() && c == 1.0);
    let (s, c) = sin_cos(0.0f64);
    assert!(s == 0.0 && s.is_sign_positive() && c == 1.0);
    // NaN and infinities give NaN.
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let (s, c) = sin_cos(x);
        assert!(s.is_nan() && c.is_nan(), "{x}");
    }
    // Beyond 2^20 the result is libm's, bit for bit.
    let above = f64::from_bits(1_048_576.0f64.to_bits() + 1);
    for x in [above, -above, 3.0e6, 1.0e10, -1.0e300, f64::MAX] {
        let (s, c) = sin_cos(x);
        let (ls, lc) = libm::sincos(x);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (ls.to_bits(), lc.to_bits()),
            "{x}"
        );
    }
    // The range edge itself is in the fast path and within the bounds.
    check(1_048_576.0);
    check(-1_048_576.0);
}

/// `math::sin_cos3` gives the bits of three `sin_cos` calls, for
/// `f64` (the packed kernel) and `f32` (the staged kernel), including lanes
/// that send the group to the scalar fallback (tiny, huge, NaN, ±∞, ±0; for
/// `f32`, beyond ±8192).
#[test]
fn sin_cos3_equals_three_sin_cos() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let special = [
        0.0,
        -0.0,
        1e-300,
        -7e-9,
        f64::NAN,
        f64::INFINITY,
        -f64::INFINITY,
        2e6,
        -1_048_576.0,
        FRAC_PI_2,
        -3.0 * FRAC_PI_2,
        8192.0,
        -8192.001,
    ];
    let bits64 = |r: [(f64, f64); 3]| r.map(|(s, c)| (s.to_bits(), c.to_bits()));
    let bits32 = |r: [(f32, f32); 3]| r.map(|(s, c)| (s.to_bits(), c.to_bits()));
    for n in 0..60_000 {
        let mut x = [0.0f64; 3];
        for xi in &mut x {
            *xi = (rng.next() * 2.0 - 1.0) * if n % 2 == 0 { 12.0 } else { 1_048_576.0 };
        }
        if n % 7 == 0 {
            x[n % 3] = special[n % special.len()];
        }
        let want = [sin_cos(x[0]), sin_cos(x[1]), sin_cos(x[2])];
        assert_eq!(bits64(sin_cos3(x)), bits64(want), "{x:?}");
        let x32 = x.map(|v| v as f32);
        let want32 = x32.map(sin_cos);
        assert_eq!(bits32(sin_cos3(x32)), bits32(want32), "{x32:?}");
    }
}
