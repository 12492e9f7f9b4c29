//! Symmetric eigenvalues and singular values, by Jacobi rotations.
//!
//! One rotation, [`rotation`], serves two drivers:
//!
//! - two-sided cyclic Jacobi on a symmetric matrix `A` (rotations
//!   `A ← Gᵀ A G`): [`symmetric_eigenvalues`] for any size (the rigidity
//!   Gram matrix `RᵀR`), [`sym_eigenvalues3`] for a 3×3 (the impedance
//!   gains);
//! - one-sided (Hestenes) Jacobi on the columns of a matrix `J`
//!   (rotations `J ← J G`): [`singular_values`] for any size (the
//!   triangular factor of the rigidity matrix), [`singular_values3`] for a
//!   3×3 (the arms' singularity measures). It is the two-sided iteration on
//!   `JᵀJ` without forming `JᵀJ`: the Gram entries of a column pair are
//!   computed from the columns, which keeps small singular values accurate
//!   (eigenvalues of an explicit `JᵀJ` give `σ_min` only to `~√ε σ_max`).
//!
//! No allocation, bounded cost, never a panic; NaN input gives NaN output.

use nalgebra::{Matrix3, Vector3};

use super::{Real, c, sqrt};

/// The Jacobi rotation that diagonalises the symmetric 2×2
/// `[[a_pp, a_pq], [a_pq, a_qq]]` (Golub & Van Loan §8.5.2), as
/// `(t, c, s)`:
///
/// ```text
/// θ = (a_qq − a_pp) / (2 a_pq),   t = sign(θ) / (|θ| + √(θ² + 1)),
/// c = 1 / √(t² + 1),   s = t c
/// ```
///
/// `t = tan φ` is the smaller root of `t² + 2θt − 1 = 0`, so the angle is
/// at most `π/4` (the rotation stays close to the identity, which is what
/// makes the iteration converge); `sign(0) = +1`. For `|θ| > 10¹⁵`,
/// `t = 1/(2θ)`: the same value wherever `θ²` is finite (the `1` is lost
/// in `θ² + 1`), and still a rotation where `θ²` overflows. The caller
/// skips pairs with `a_pq = 0`.
#[inline(always)]
pub(crate) fn rotation<T: Real>(app: T, aqq: T, apq: T) -> (T, T, T) {
    let theta = (aqq - app) / (c::<T>(2.0) * apq);
    let t = if theta.abs() > c(1e15) {
        c::<T>(0.5) / theta
    } else {
        let s = if theta < T::zero() {
            -T::one()
        } else {
            T::one()
        };
        s / (theta.abs() + sqrt(theta * theta + T::one()))
    };
    let cs = T::one() / sqrt(t * t + T::one());
    (t, cs, t * cs)
}

/// Largest number of sweeps of [`symmetric_eigenvalues`]. Jacobi converges
/// quadratically once the off-diagonal part is small; the stopping test
/// ends it long before this bound.
const MAX_SWEEPS: usize = 60;

/// A row-major `m × m` matrix over the first `m²` entries of a slice, with
/// total indexing: the Jacobi loops only index with rows and columns below
/// `m`, which [`Square::new`] makes fit, but the compiler cannot prove
/// `r m + c < m²`; a read outside would give zero and a write outside would
/// be dropped, so these routines have no panic path (they run when a
/// controller is built, which must not panic either).
pub(crate) struct Square<'a, T> {
    m: usize,
    a: &'a mut [T],
}

impl<'a, T: Real> Square<'a, T> {
    /// The `m × m` matrix in `a`; with fewer than `m²` entries in `a`, the
    /// largest `m'` with `m'² ≤ a.len()` instead of `m`.
    pub(crate) fn new(m: usize, a: &'a mut [T]) -> Self {
        let mut m = m;
        while m.saturating_mul(m) > a.len() {
            m -= 1;
        }
        Self { m, a }
    }

    /// The order `m`.
    pub(crate) fn order(&self) -> usize {
        self.m
    }

    /// Entry `(r, c)`.
    #[inline]
    pub(crate) fn at(&self, r: usize, c: usize) -> T {
        self.a.get(r * self.m + c).copied().unwrap_or(T::zero())
    }

    /// Sets entry `(r, c)` to `v`.
    #[inline]
    pub(crate) fn set(&mut self, r: usize, c: usize, v: T) {
        if let Some(x) = self.a.get_mut(r * self.m + c) {
            *x = v;
        }
    }

    /// The whole slice, the matrix first.
    pub(crate) fn into_slice(self) -> &'a mut [T] {
        self.a
    }
}

/// Eigenvalues of the symmetric `m × m` matrix stored row-major in `a`, by
/// cyclic Jacobi rotations ([`rotation`], applied in Rutishauser's form
/// with `τ = s / (1 + c)`), until the squared off-diagonal mass is at most
/// `ε²` of the squared Frobenius norm (or after 60 sweeps). Returns them
/// sorted ascending in the first `m` entries of `a` (the rest of `a` is
/// left scrambled; NaN stays where the sort finds it).
///
/// Only the upper triangle drives the rotations; the matrix should be
/// symmetric. With fewer than `m²` entries in `a`, the largest `m'` with
/// `m'² ≤ a.len()` is used instead of `m`.
pub(crate) fn symmetric_eigenvalues<T: Real>(m: usize, a: &mut [T]) -> &mut [T] {
    let mut sq = Square::new(m, a);
    let m = sq.order();
    let total: T = sq.a.iter().take(m * m).fold(T::zero(), |s, &v| s + v * v);
    let stop = total * T::EPSILON * T::EPSILON;
    for _sweep in 0..MAX_SWEEPS {
        if off_diagonal_mass(&sq) <= stop {
            break;
        }
        for p in 0..m {
            for q in (p + 1)..m {
                rotate_two_sided(&mut sq, p, q);
            }
        }
    }
    for i in 0..m {
        let d = sq.at(i, i);
        if let Some(x) = sq.a.get_mut(i) {
            *x = d;
        }
    }
    let eig = sq.into_slice().get_mut(..m).unwrap_or_default();
    insertion_sort(eig);
    eig
}

/// `Σ_{p<q} a_pq²` of the square matrix `a`.
fn off_diagonal_mass<T: Real>(a: &Square<'_, T>) -> T {
    let mut off = T::zero();
    for p in 0..a.m {
        for q in (p + 1)..a.m {
            off += a.at(p, q) * a.at(p, q);
        }
    }
    off
}

/// `A ← Gᵀ A G` for the rotation [`rotation`] of the pair `(p, q)`, `p < q`,
/// on the square matrix `a`: `a_pq` becomes 0, `a_pp ← a_pp − t a_pq`,
/// `a_qq ← a_qq + t a_pq`, and rows and columns `p`, `q` rotate (both
/// triangles written).
#[inline]
fn rotate_two_sided<T: Real>(a: &mut Square<'_, T>, p: usize, q: usize) {
    let apq = a.at(p, q);
    if apq == T::zero() {
        return;
    }
    let app = a.at(p, p);
    let aqq = a.at(q, q);
    let (t, cs, sn) = rotation(app, aqq, apq);
    let tau = sn / (T::one() + cs);
    a.set(p, p, app - t * apq);
    a.set(q, q, aqq + t * apq);
    a.set(p, q, T::zero());
    a.set(q, p, T::zero());
    for r in 0..a.m {
        if r == p || r == q {
            continue;
        }
        let g = a.at(r, p);
        let h = a.at(r, q);
        let rp = g - sn * (h + g * tau);
        let rq = h + sn * (g - h * tau);
        a.set(r, p, rp);
        a.set(p, r, rp);
        a.set(r, q, rq);
        a.set(q, r, rq);
    }
}

/// Singular values of the square matrix stored row-major in `a` (`m × m`,
/// or the largest square that fits, as [`symmetric_eigenvalues`]), by
/// one-sided (Hestenes) Jacobi on its columns: a column pair `(a_p, a_q)`
/// with `α = |a_p|²`, `β = |a_q|²`, `γ = a_p·a_q` is the Gram matrix
/// `[[α, γ], [γ, β]]`, and its [`rotation`] `(c, s)` makes the pair
/// orthogonal, `(a_p, a_q) ← (c a_p − s a_q, s a_p + c a_q)`. This is the
/// two-sided iteration on `AᵀA` without forming `AᵀA`, so small singular
/// values keep their accuracy (a few `ε σ_max` absolute). A pair counts as
/// orthogonal once `|γ| ≤ ε √α √β` (a column whose squared norm underflows
/// to zero is orthogonal to all); the sweeps stop after one with no
/// rotation, or after 60. Returns the column norms, the singular values,
/// sorted ascending in the first `m` entries of `a`.
pub(crate) fn singular_values<T: Real>(m: usize, a: &mut [T]) -> &mut [T] {
    let mut sq = Square::new(m, a);
    let m = sq.order();
    let gram = |a: &Square<'_, T>, p: usize, q: usize| {
        (0..m).fold([T::zero(); 3], |[al, be, ga], k| {
            let (x, y) = (a.at(k, p), a.at(k, q));
            [al + x * x, be + y * y, ga + x * y]
        })
    };
    for _sweep in 0..MAX_SWEEPS {
        let mut rotated = false;
        for p in 0..m {
            for q in (p + 1)..m {
                let [al, be, ga] = gram(&sq, p, q);
                if ga.abs() <= T::EPSILON * sqrt(al) * sqrt(be) {
                    continue;
                }
                let (t, cs, sn) = rotation(al, be, ga);
                // `t = 0`: `γ` too small against `β − α` to turn the pair.
                if t == T::zero() {
                    continue;
                }
                rotated = true;
                for k in 0..m {
                    let (x, y) = (sq.at(k, p), sq.at(k, q));
                    sq.set(k, p, cs * x - sn * y);
                    sq.set(k, q, sn * x + cs * y);
                }
            }
        }
        if !rotated {
            break;
        }
    }
    for j in 0..m {
        let n2 = (0..m).fold(T::zero(), |s, k| s + sq.at(k, j) * sq.at(k, j));
        // Into entry `(0, j)`, which the later columns' norms do not read.
        sq.set(0, j, sqrt(n2));
    }
    let sigma = sq.into_slice().get_mut(..m).unwrap_or_default();
    insertion_sort(sigma);
    sigma
}

/// Ascending insertion sort by `<`: never panics, whatever the values
/// (a NaN compares false and stays in place).
fn insertion_sort<T: Real>(v: &mut [T]) {
    for i in 1..v.len() {
        let mut j = i;
        while j > 0 && v[j] < v[j - 1] {
            v.swap(j, j - 1);
            j -= 1;
        }
    }
}

/// Eigenvalues of the symmetric 3×3 `a`, ascending, by
/// [`symmetric_eigenvalues`] on the symmetric part of `a / max |a_ij|` (so
/// no square overflows or underflows), scaled back.
///
/// Accurate to a few ulps of `max |a_ij|` whatever the eigenvalue
/// multiplicities, unlike the trigonometric closed form, which loses half
/// the digits near a double eigenvalue. Finite input gives finite output;
/// the zero matrix gives zeros; a matrix whose largest entry is not finite
/// gives NaN.
pub(crate) fn sym_eigenvalues3<T: Real>(a: &Matrix3<T>) -> Vector3<T> {
    let scale = a.amax();
    if scale == T::zero() || !scale.finite() {
        return Vector3::repeat(scale * T::zero());
    }
    let b = a / scale;
    let s = (b + b.transpose()) * c::<T>(0.5);
    // Exactly symmetric: row-major and column-major storage agree.
    let mut w = [T::zero(); 9];
    for (wi, &si) in w.iter_mut().zip(s.iter()) {
        *wi = si;
    }
    symmetric_eigenvalues(3, &mut w);
    Vector3::new(w[0], w[1], w[2]) * scale
}

/// One-sided Jacobi sweeps done at most by [`singular_values3`]: 3 rotations
/// each.
const SVD_SWEEPS: usize = 5;

/// Singular values `σ1 ≥ σ2 ≥ σ3 ≥ 0` of a 3×3 matrix by one-sided
/// (Hestenes) Jacobi on its columns.
///
/// A column pair `(a, b)` with `α = |a|²`, `β = |b|²`, `γ = a·b` is the
/// 2×2 Gram matrix `[[α, γ], [γ, β]]`; its [`rotation`] `(c, s)` makes the
/// pair orthogonal: `(a, b) ← (c a − s b, s a + c b)`. A sweep rotates the
/// pairs (1,2), (1,3), (2,3), skipping a pair already orthogonal to working
/// precision (`|γ| ≤ 4ε √(αβ)`, the rounding level of a dot product). The
/// iteration stops after a sweep with no rotation, or after 5 sweeps (at
/// most 15 rotations). Convergence is quadratic: a dense 3×3 needs 3 or 4
/// sweeps that rotate; a Jacobian with one column orthogonal to the other
/// two needs a single rotation. The singular values are then the column
/// norms, sorted.
///
/// Accuracy: each `σ_i` is within `32 ε σ1` of the exact singular value,
/// near and at singularities too (measured: up to `8 ε σ1` in `f64`,
/// `4.3 ε σ1` in `f32`, on 2·10⁵ random matrices with zero, double, tiny
/// and graded spectra). When the largest entry `m` lies outside
/// `[1e-9, 1e9]` the matrix is first divided by `m` (and the values
/// multiplied back), so `|column|²` neither overflows nor underflows: any
/// finite matrix gives finite values unless `σ1` itself exceeds the type's
/// range. Non-finite input gives non-finite output.
pub(crate) fn singular_values3<T: Real>(j: &Matrix3<T>) -> Vector3<T> {
    let m = j.amax();
    let in_range = m >= c(1e-9) && m <= c(1e9);
    if in_range || !(m > T::zero() && m.finite()) {
        // The usual case; or zero, or non-finite (NaN flows through).
        return one_sided(j);
    }
    one_sided(&(j / m)) * m
}

/// [`singular_values3`] without the range scaling.
fn one_sided<T: Real>(j: &Matrix3<T>) -> Vector3<T> {
    let col = |k: usize| [j[(0, k)], j[(1, k)], j[(2, k)]];
    let (mut c0, mut c1, mut c2) = (col(0), col(1), col(2));
    for _ in 0..SVD_SWEEPS {
        // Non-short-circuit `|`: every pair is visited in every sweep.
        let rotated = rotate_columns(&mut c0, &mut c1)
            | rotate_columns(&mut c0, &mut c2)
            | rotate_columns(&mut c1, &mut c2);
        if !rotated {
            break;
        }
    }
    let norm = |x: &[T; 3]| sqrt(dot3(x, x));
    // Sorting network on named values, no indexing (NaN stays in place,
    // still reaching the output).
    let (s0, s1) = descending(norm(&c0), norm(&c1));
    let (s1, s2) = descending(s1, norm(&c2));
    let (s0, s1) = descending(s0, s1);
    Vector3::new(s0, s1, s2)
}

/// `(a, b)` in descending order; kept as is when they compare false
/// (NaN).
#[inline(always)]
fn descending<T: Real>(a: T, b: T) -> (T, T) {
    if a < b { (b, a) } else { (a, b) }
}

#[inline(always)]
fn dot3<T: Real>(x: &[T; 3], y: &[T; 3]) -> T {
    x[0] * y[0] + x[1] * y[1] + x[2] * y[2]
}

/// One Jacobi rotation making columns `x`, `y` orthogonal; `false` (and no
/// change) when they already are to working precision. Not inlined: one
/// copy serves the three pairs.
#[inline(never)]
fn rotate_columns<T: Real>(x: &mut [T; 3], y: &mut [T; 3]) -> bool {
    let g = dot3(x, y);
    let (al, be) = (dot3(x, x), dot3(y, y));
    // A 3-term dot product of orthogonal columns rounds to up to ~1.5 ε|x||y|.
    // Also true for g = 0 (zero columns); false for NaN, which then flows to
    // the output.
    if g.abs() <= T::EPSILON * c(4.0) * sqrt(al * be) {
        return false;
    }
    let (_, cs, sn) = rotation(al, be, g);
    for k in 0..3 {
        let (a, b) = (x[k], y[k]);
        x[k] = a * cs - b * sn;
        y[k] = a * sn + b * cs;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_spectrum() {
        // [[2,1,0],[1,2,0],[0,0,5]] has eigenvalues 1, 3, 5.
        let mut a = [2.0f64, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 5.0];
        let e = symmetric_eigenvalues(3, &mut a);
        for (got, want) in e.iter().zip([1.0, 3.0, 5.0]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }

    /// A slice shorter than `m²` is read as the largest square that fits,
    /// and NaN entries give NaN, never a panic.
    #[test]
    fn short_slice_and_nan_do_not_panic() {
        let mut a = [2.0f64, 1.0, 1.0, 2.0, 9.0];
        let e = symmetric_eigenvalues(3, &mut a);
        assert_eq!(e.len(), 2);
        assert!((e[0] - 1.0).abs() < 1e-12 && (e[1] - 3.0).abs() < 1e-12);
        let mut n = [f64::NAN, 1.0, 1.0, 0.0];
        let e = symmetric_eigenvalues(2, &mut n);
        assert!(e.iter().any(|x| x.is_nan()));
        let s = singular_values3(&Matrix3::<f32>::repeat(f32::NAN));
        assert!(s.iter().any(|x| x.is_nan()));
    }

    fn eig_known<T: Real>(tol: f64) {
        // Rotated diag(3, 1, 1): a double eigenvalue, the hard case for
        // the trigonometric closed form.
        let r = nalgebra::Rotation3::from_euler_angles(c::<T>(0.3), c::<T>(-0.7), c::<T>(1.1));
        let d = Matrix3::from_diagonal(&Vector3::new(c::<T>(3.0), c::<T>(1.0), c::<T>(1.0)));
        let a = r.matrix() * d * r.matrix().transpose();
        let e = sym_eigenvalues3(&a);
        assert!((e.x.as_f64() - 1.0).abs() < tol, "{e}");
        assert!((e.y.as_f64() - 1.0).abs() < tol, "{e}");
        assert!((e.z.as_f64() - 3.0).abs() < tol, "{e}");
        // Indefinite.
        let b = Matrix3::new(
            c::<T>(1.0),
            c::<T>(2.0),
            c::<T>(0.0),
            c::<T>(2.0),
            c::<T>(1.0),
            c::<T>(0.0),
            c::<T>(0.0),
            c::<T>(0.0),
            c::<T>(5.0),
        );
        let e = sym_eigenvalues3(&b);
        assert!((e.x.as_f64() + 1.0).abs() < tol, "{e}");
        assert!((e.y.as_f64() - 3.0).abs() < tol, "{e}");
        assert!((e.z.as_f64() - 5.0).abs() < tol, "{e}");
        assert_eq!(sym_eigenvalues3(&Matrix3::<T>::zeros()), Vector3::zeros());
    }

    /// Against nalgebra's symmetric eigensolver (an independent method) on
    /// random symmetric matrices, graded and with repeated eigenvalues.
    fn eig_vs_nalgebra<T: Real>(tol: f64) {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for k in 0..2000 {
            let r = nalgebra::Rotation3::from_euler_angles(3.0 * rnd(), 3.0 * rnd(), 3.0 * rnd());
            let mut d = [rnd(), rnd(), rnd()];
            if k % 3 == 0 {
                d[1] = d[0];
            }
            if k % 5 == 0 {
                d[2] *= 1e-6;
            }
            let a64 =
                r.matrix() * Matrix3::from_diagonal(&Vector3::from(d)) * r.matrix().transpose();
            let a = a64.map(T::of_f64);
            let got = sym_eigenvalues3(&a);
            let mut want: [f64; 3] = a.map(|x| x.as_f64()).symmetric_eigen().eigenvalues.into();
            want.sort_by(|x, y| x.partial_cmp(y).unwrap());
            for (g, w) in got.iter().zip(want) {
                assert!((g.as_f64() - w).abs() <= tol, "{a}: {got} vs {want:?}");
            }
        }
    }

    #[test]
    fn eigenvalues3_match_nalgebra_f32() {
        eig_vs_nalgebra::<f32>(2e-6);
    }

    #[test]
    fn eigenvalues3_match_nalgebra_f64() {
        eig_vs_nalgebra::<f64>(1e-14);
    }

    #[test]
    fn eigenvalues3_f32() {
        eig_known::<f32>(1e-5);
    }

    #[test]
    fn eigenvalues3_f64() {
        eig_known::<f64>(1e-13);
    }
}
