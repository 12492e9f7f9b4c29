//! The Colgate–Schenkel passivity bound of the sampled impedance law.

use nalgebra::{Matrix3, Vector3};

use super::Impedance;
use crate::Real;
use crate::math::{c, sym_eigenvalues3};

/// Passivity margins of an [`Impedance`] rendered on a device with
/// physical viscous damping `b` (N·s/m per Cartesian axis), sampled with
/// period `T` and a zero-order hold.
///
/// # The bound
///
/// Colgate & Schenkel (1997): a 1-DOF device of mass `m` and damping `b`,
/// sampled every `T`, rendering the discrete law `F(z) = −H(z) x(z)`
/// through a zero-order hold, is passive iff for all `0 ≤ ωT ≤ π`
///
/// ```text
/// b > T / (2 (1 − cos ωT)) · Re{ (1 − e^{−jωT}) H(e^{jωT}) }.
/// ```
///
/// For a stiffness `K` plus a backward-difference damper `B` this is the
/// familiar `b > K T/2 + |B|`. This library's law (see the
/// [module docs](super)) is `H = K + D h(z) + M h(z)²` with the Tustin
/// dirty derivative `h(z) = γ (1 − z⁻¹)/(1 − β z⁻¹)`; the right-hand side
/// is then `(T/2) K + g_D(ωT) D + g_M(ωT) M` and, for `0 < ω_c T ≤ 2`, both
/// `g_D` and `g_M` peak at the Nyquist frequency `ωT = π`, where
/// `h(−1) = ω_c`, giving `g_D = ω_c T/2`, `g_M = ω_c² T/2` (the tests
/// check this on a dense frequency grid). The bound becomes
///
/// ```text
/// b > (T/2) (K + ω_c D + ω_c² M) =: (T/2) S        (per axis)
/// ```
///
/// which is exactly `b > K T/2 + D` at `ω_c = 2/T`, `M = 0`. Note the
/// virtual mass: at `ω_c = 2/T` it costs `2 M / T` of device damping, so a
/// rendered mass needs a low cutoff.
///
/// # Matrices
///
/// With symmetric PSD gains and `B = diag(b)`, the matrix form of the
/// condition, `B − (T/2) S ≻ 0` for `P = B − (T/2) S`, is sufficient
/// (every frequency's term is `⪯ (T/2) S` because `D, M ⪰ 0`) and is
/// necessary and sufficient for diagonal gains. The per-axis margin
/// reported is the Gershgorin bound `P_ii − Σ_{j≠i} |P_ij|`: conservative
/// (all positive ⇒ `P ≻ 0`), exact for diagonal gains, and in N·s/m, the
/// unit of `b`. [`matrix_margin`](Self::matrix_margin) is `λ_min(P)`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct PassivityReport<T: Real> {
    /// Per-axis margin `P_ii − Σ_{j≠i} |P_ij|` (N·s/m); passive where `> 0`.
    pub margin: Vector3<T>,
    /// Smallest eigenvalue of `P = diag(b) − (T/2)(K + ω_c D + ω_c² M)`
    /// (N·s/m); the gains are passive if it is `> 0`.
    pub matrix_margin: T,
    /// The device damping `(T/2) Σ_j |S_ij|` each axis needs (N·s/m): the
    /// margin is `b_i` minus this.
    pub required_damping: Vector3<T>,
}

impl<T: Real> PassivityReport<T> {
    pub(crate) fn new(cfg: &Impedance<T>, b: Vector3<T>) -> Self {
        let w = cfg.cutoff;
        let s = (cfg.stiffness + cfg.damping * w + cfg.mass * (w * w)) * (cfg.period * c::<T>(0.5));
        let p = Matrix3::from_diagonal(&b) - s;
        let mut margin = Vector3::zeros();
        let mut required = Vector3::zeros();
        for i in 0..3 {
            let mut off = T::zero();
            let mut req = T::zero();
            for j in 0..3 {
                req += s[(i, j)].abs();
                if j != i {
                    off += p[(i, j)].abs();
                }
            }
            margin[i] = p[(i, i)] - off;
            required[i] = req;
        }
        Self {
            margin,
            matrix_margin: sym_eigenvalues3(&p).x,
            required_damping: required,
        }
    }

    /// `true` when every per-axis margin is positive (which implies
    /// `matrix_margin > 0`).
    pub fn is_passive(&self) -> bool {
        self.margin.iter().all(|&m| m > T::zero())
    }
}
