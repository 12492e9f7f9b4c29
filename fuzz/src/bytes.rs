//! Decoding fuzz input into integers and floats that hit the edge cases.
//!
//! Past the end of the input every read returns zero (integers) or a
//! moderate value (floats), so short inputs still run the whole harness.

use hitl_formation::Real;
use nalgebra::{Matrix3, SVector, Vector3};

/// A cursor over the fuzz input.
pub struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Bytes<'a> {
    /// A cursor at the start of `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }

    /// `true` once the input is used up.
    pub fn is_empty(&self) -> bool {
        self.pos >= self.data.len()
    }

    /// The next byte (0 past the end).
    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }

    /// A boolean from one byte.
    pub fn bool(&mut self) -> bool {
        self.u8() & 1 == 1
    }

    /// A value in `0..n` (`n ≥ 1`) from one byte.
    pub fn below(&mut self, n: usize) -> usize {
        usize::from(self.u8()) % n.max(1)
    }

    fn u64(&mut self) -> u64 {
        let mut v = 0u64;
        for _ in 0..8 {
            v = (v << 8) | u64::from(self.u8());
        }
        v
    }

    fn u16(&mut self) -> u16 {
        (u16::from(self.u8()) << 8) | u16::from(self.u8())
    }

    /// A float of type `T`: one tag byte picks NaN, ±∞, ±0, a subnormal,
    /// a huge value, the type's extremes, raw bits, or (most often) a
    /// moderate value; the values are those of `T` (an `f32` subnormal for
    /// `f32`, not an `f64` one that would round to zero).
    pub fn real<T: Real>(&mut self) -> T {
        let f32_mode = T::EPSILON.as_f64() > 1e-10;
        let tag = self.u8();
        let v = match tag {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 0.0,
            4 => -0.0,
            5 => {
                // Subnormal of T.
                let m = self.u16().max(1);
                if f32_mode {
                    f64::from(f32::from_bits(u32::from(m)))
                } else {
                    f64::from_bits(u64::from(m))
                }
            }
            6 => {
                // Near the type's maximum, either sign.
                let s = if self.bool() { -1.0 } else { 1.0 };
                let max = if f32_mode {
                    f64::from(f32::MAX)
                } else {
                    f64::MAX
                };
                s * max / (1.0 + f64::from(self.u8()))
            }
            7 => {
                // Huge: 1e10 .. 1e(max exponent).
                let s = if self.bool() { -1.0 } else { 1.0 };
                let emax = if f32_mode { 38.0 } else { 308.0 };
                let e = 10.0 + (emax - 10.0) * f64::from(self.u8()) / 255.0;
                s * 10f64.powf(e)
            }
            8 => {
                // Tiny but normal: 1e-(min exponent) .. 1e-6.
                let s = if self.bool() { -1.0 } else { 1.0 };
                let emin = if f32_mode { 37.0 } else { 307.0 };
                let e = 6.0 + (emin - 6.0) * f64::from(self.u8()) / 255.0;
                s * 10f64.powf(-e)
            }
            9 => {
                // Raw bits of T.
                let bits = self.u64();
                if f32_mode {
                    f64::from(f32::from_bits(bits as u32))
                } else {
                    f64::from_bits(bits)
                }
            }
            10 => f64::from(self.u8()) - 128.0,
            11 => T::EPSILON.as_f64() * f64::from(self.u8()),
            _ => {
                // Moderate: a 16-bit fixed-point value in about [-8, 8].
                f64::from(self.u16() as i16) / 4096.0
            }
        };
        T::of_f64(v)
    }

    /// A float that is finite and moderate (about [-8, 8]) unless the next
    /// byte asks for an arbitrary one.
    pub fn mostly_moderate<T: Real>(&mut self) -> T {
        if self.u8() < 16 {
            self.real()
        } else {
            T::of_f64(f64::from(self.u16() as i16) / 4096.0)
        }
    }

    /// A finite value in `(0, hi]`, mostly moderate.
    pub fn positive<T: Real>(&mut self, hi: f64) -> T {
        let v = (f64::from(self.u16()) + 1.0) / 65536.0 * hi;
        T::of_f64(v)
    }

    /// A vector of [`Bytes::real`] entries.
    pub fn vector<T: Real, const D: usize>(&mut self) -> SVector<T, D> {
        SVector::from_fn(|_, _| self.real())
    }

    /// A vector of [`Bytes::mostly_moderate`] entries.
    pub fn vector_moderate<T: Real, const D: usize>(&mut self) -> SVector<T, D> {
        SVector::from_fn(|_, _| self.mostly_moderate())
    }

    /// A 3-vector of [`Bytes::real`] entries.
    pub fn vec3<T: Real>(&mut self) -> Vector3<T> {
        self.vector::<T, 3>()
    }

    /// A 3×3 matrix of [`Bytes::real`] entries.
    pub fn mat3<T: Real>(&mut self) -> Matrix3<T> {
        Matrix3::from_fn(|_, _| self.real())
    }
}

/// `true` for `f32`.
pub fn is_f32<T: Real>() -> bool {
    T::EPSILON.as_f64() > 1e-10
}

/// `true` when every entry is finite.
pub fn all_finite<T: Real, const R: usize, const C: usize>(m: &nalgebra::SMatrix<T, R, C>) -> bool {
    m.iter().all(|x| x.finite())
}

/// The largest absolute entry as `f64`.
pub fn amax<T: Real, const R: usize, const C: usize>(m: &nalgebra::SMatrix<T, R, C>) -> f64 {
    m.iter().fold(0.0f64, |a, x| a.max(x.as_f64().abs()))
}

/// The Euclidean norm in `f64` without overflow (for checks).
pub fn norm64<T: Real, const D: usize>(v: &SVector<T, D>) -> f64 {
    let m = amax(v);
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    v.iter()
        .map(|x| (x.as_f64() / m).powi(2))
        .sum::<f64>()
        .sqrt()
        * m
}
