//! The finiteness check of the control path: add every value, test once.
//!
//! The proof is in the docs of [`FiniteCheck`].

use nalgebra::{Matrix, Storage};

use super::Real;

/// Accumulates values so that one test tells whether all were finite.
///
/// # Why one sum decides
///
/// In IEEE-754 arithmetic a NaN operand gives a NaN sum, `+∞ + x` is `+∞`
/// or NaN for every `x`, and the same holds for `−∞`. So if any added value
/// is NaN or infinite, the sum is not finite. Read the other way round: a
/// **finite sum proves every added value finite.**
///
/// The converse does not hold: finite values can overflow to `±∞` when
/// added (two values near `T::MAX`). A non-finite sum therefore means "some
/// value was non-finite, *or* the values were too large to add". Callers
/// treat both alike (as bad input), or, where the difference matters, name
/// the culprit with [`all_finite`] on the cold path.
///
/// ```
/// use hitl_formation::math::FiniteCheck;
/// use hitl_formation::nalgebra::Vector3;
///
/// let mut check = FiniteCheck::new();
/// check.add(1.5_f64);
/// check.add_all(&Vector3::new(0.0, -2.0, 3.0));
/// assert!(check.all_finite());
/// check.add(f64::NAN);
/// assert!(!check.all_finite());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FiniteCheck<T> {
    sum: T,
}

impl<T: Real> Default for FiniteCheck<T> {
    /// [`FiniteCheck::new`].
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real> FiniteCheck<T> {
    /// An empty check: the sum of nothing, `−0`, finite. `−0` because it is
    /// the identity of IEEE 754 addition (`−0 + x = x` for every `x`, while
    /// `+0 + (−0) = +0`), so the sum of the added values is exactly their
    /// own sum.
    #[inline]
    pub fn new() -> Self {
        Self { sum: -T::zero() }
    }

    /// Adds one value.
    #[inline]
    pub fn add(&mut self, x: T) {
        self.sum += x;
    }

    /// Adds every entry of a vector or matrix.
    #[inline]
    pub fn add_all<R, C, S>(&mut self, m: &Matrix<T, R, C, S>)
    where
        R: nalgebra::Dim,
        C: nalgebra::Dim,
        S: Storage<T, R, C>,
    {
        for &x in m.iter() {
            self.sum += x;
        }
    }

    /// `true` when every value added so far was finite and their sum did
    /// not overflow; `false` otherwise (see the module docs).
    #[inline]
    pub fn all_finite(&self) -> bool {
        self.sum.finite()
    }
}

/// `true` when every value is finite, tested one by one: exact, whatever
/// the magnitudes (an overflowing sum of finite values does not count).
/// For the cold paths that name the culprit after a [`FiniteCheck`]
/// failed, and for checks of a few values off the hot path.
pub fn all_finite<T: Real>(xs: &[T]) -> bool {
    xs.iter().all(|x| x.finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn decides<T: Real>() {
        let mut ok = FiniteCheck::<T>::new();
        assert!(ok.all_finite(), "the empty check is finite");
        ok.add_all(&Vector3::new(T::one(), -T::one(), T::zero()));
        assert!(ok.all_finite());
        for bad in [
            T::of_f64(f64::NAN),
            T::max_value().unwrap() * T::of_f64(2.0),
        ] {
            let mut c = ok;
            c.add(bad);
            assert!(!c.all_finite());
            c.add(-bad);
            assert!(!c.all_finite(), "±∞ and NaN do not cancel");
        }
        // The documented caveat: finite values that overflow when added.
        let mut big = FiniteCheck::<T>::new();
        big.add(T::max_value().unwrap());
        big.add(T::max_value().unwrap());
        assert!(!big.all_finite());
        assert!(all_finite(&[T::max_value().unwrap(); 2]));
        assert!(!all_finite(&[T::one(), T::of_f64(f64::NAN)]));
    }

    #[test]
    fn decides_f32() {
        decides::<f32>();
    }

    #[test]
    fn decides_f64() {
        decides::<f64>();
    }
}
