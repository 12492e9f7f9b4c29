//! The discrete-time stability certificate of law (9) as it is run: sampled
//! at a period `T`, with `ė` from a [`RateSource`], on single integrators
//! that may lag.
//!
//! **Model.** Agents follow the law's output through an optional
//! first-order actuator lag `τ` discretised exactly (`β = 1 − e^{−T/τ}`,
//! `β = 1` without lag), then one Euler step:
//!
//! ```text
//! v⁺ = v + β (u − v),    x⁺ = x + T v⁺
//! ```
//!
//! (a follower arm's resolved rate maps `u` to joint rates and back without
//! changing it, away from singularities, so this is also its model). The
//! leaders, if any, are held still. The law is linearised at a realisation
//! `x*` of the shape, where `e ≈ 2 R δx`; in edge coordinates `e` and with
//! `G = 2 R_F R_Fᵀ` (`R_F`: the columns of the followers), the loop is
//!
//! ```text
//! e⁺ = e + T ζ⁺,   ζ⁺ = (1 − β) ζ + β ν,   ν = −G (Δ e + H ė̂)
//! ```
//!
//! with `ζ = 2 R_F v` and the rate estimate `ė̂` of the source:
//!
//! - measured: the plant's velocity at the sample, `ė̂ = ζ` (without lag
//!   that is the previous command);
//! - filtered ([`DifferenceFilter`], `α`, filter period `T_f`):
//!   `ė̂_n = (1 − α) ė̂_{n−1} + (α/T_f)(e_n − e_{n−1})`, the recursion the
//!   filter runs (the raw difference is `α = 1`);
//! - exact: `ν = −G (I + H G)⁻¹ Δ e`, the linear solve of the exact source.
//!
//! **Method.** Stable means every eigenvalue of this linear map lies inside
//! the unit circle, apart from the neutral directions that no `e = 2R_F δx`
//! reaches (rigid motions, self-stresses), which are removed.
//!
//! - Uniform gains: `Δ = δI`, `H = ηI`, so the map splits along the
//!   eigenvalues `μ > 0` of `G` (the nonzero eigenvalues of `M = 2R_FᵀR_F`);
//!   per mode, with `P(z) = T z β / ((z − 1)(z − 1 + β))` the plant, the
//!   characteristic polynomial is `(z − 1)(z − 1 + β) D(z) + T z β N(z)` for
//!   the controller `N/D` of the source (degree 2 or 3), decided by the
//!   Schur–Cohn test (the Jury test in recursive form) and its spectral
//!   radius found by bisection on the radius of the circle that the same
//!   test accepts (to the type's precision).
//! - Per-edge gains: the full map in the coordinates `(e, s, ζ)`
//!   (`s = ė̂ − (α/T_f) e`), size `3|E|`, and its spectral radius by
//!   Gelfand's formula `ρ = lim ‖Aᵏ‖^{1/k}` with `k = 2^j` by repeated
//!   squaring and rescaling. The Frobenius norm bounds `ρ` from above for
//!   every `k`, and the excess is at most a factor `(κ √(3|E|) · k^p)^{1/k}`
//!   (`κ` the condition of the eigenvectors, `p + 1` the largest Jordan
//!   block): with `k = 2^40` (`f64`) or `2^24` (`f32`) it is below the
//!   type's rounding for every realistic `κ`. The method's answer is thus
//!   safe: a certificate that says stable is not fooled by the iteration.
//!
//! The per-mode polynomial of the filtered source, its Jury conditions and
//! the closed-form sufficient bounds that follow are derived in
//! `docs/design.md#the-sampled-law-9`.

use nalgebra::{SMatrix, SVector};

use crate::error::{Limit, Value};
use crate::formation::law::check_parameter;
use crate::formation::{DifferenceFilter, Formation, FormationLaw, LawError, ModifiedLaw, RateSource};
use crate::framework::check_positions;
use crate::math::{Square, symmetric_eigenvalues};
use crate::graph::Graph;
use crate::math::{Real, c, sqrt};

/// The sampled loop a [`Certificate`] is about: the loop period, the source
/// of `ė`, and an optional first-order actuator lag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledLoop<T> {
    period: T,
    rate: RateSource<T>,
    lag: T,
}

impl<T: Real> SampledLoop<T> {
    /// The loop that runs the law every `period` seconds with edge rates
    /// from `rate`, on ideal single integrators (no lag). A filtered source
    /// keeps its own period `T_f` and `α`: a filter built for another
    /// period than the loop's is analysed as it then runs.
    ///
    /// # Errors
    /// [`LawError::InvalidParameter`] (`"period"`) unless `period` and
    /// `1/period` are finite and positive.
    pub fn try_new(period: T, rate: RateSource<T>) -> Result<Self, LawError> {
        check_parameter("period", period, Limit::Positive)?;
        check_parameter("period", T::one() / period, Limit::Positive)?;
        Ok(Self {
            period,
            rate,
            lag: T::zero(),
        })
    }

    /// The same loop with a first-order actuator lag of time constant `lag`
    /// (s; zero for none), discretised exactly as the follower plants do.
    ///
    /// # Errors
    /// [`LawError::InvalidParameter`] (`"actuator_lag"`) unless `lag` is
    /// finite and non-negative.
    pub fn with_actuator_lag(mut self, lag: T) -> Result<Self, LawError> {
        check_parameter("actuator_lag", lag, Limit::NonNegative)?;
        self.lag = lag;
        Ok(self)
    }

    /// The loop period `T` (s).
    pub fn period(&self) -> T {
        self.period
    }

    /// The source of `ė`.
    pub fn rate(&self) -> RateSource<T> {
        self.rate
    }

    /// The actuator lag `τ` (s), zero for none.
    pub fn actuator_lag(&self) -> T {
        self.lag
    }

    /// The coefficients the linear map is built from.
    fn model(&self) -> Model<T> {
        let beta = if self.lag > T::zero() {
            T::one() - (-self.period / self.lag).exp()
        } else {
            T::one()
        };
        let rate = match self.rate {
            RateSource::Measured => Rate::Measured,
            RateSource::Exact(_) => Rate::Exact,
            RateSource::Filtered(f) => Rate::Filtered {
                a: f.alpha(),
                g: f.alpha() / f.period(),
            },
        };
        Model {
            t: self.period,
            beta,
            rate,
        }
    }
}

/// The loop's coefficients: period `t`, lag factor `beta`, rate model.
#[derive(Clone, Copy, Debug)]
struct Model<T> {
    t: T,
    beta: T,
    rate: Rate<T>,
}

/// The rate estimate: `a = α`, `g = α / T_f` (1/s).
#[derive(Clone, Copy, Debug)]
enum Rate<T> {
    Measured,
    Filtered { a: T, g: T },
    Exact,
}

/// How a [`Certificate`] was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Uniform gains: one characteristic polynomial per mode of `G`, exact
    /// to the type's precision.
    Modal {
        /// The modes counted (eigenvalues `μ > 0` of `G`).
        modes: usize,
    },
    /// Per-edge gains: the full linear map, Gelfand's formula (an upper
    /// bound on `ρ` that is tight to the type's precision).
    FullMap,
}

/// The answer: is the linearised sampled loop stable at the shape?
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Certificate<T> {
    /// Every eigenvalue of the loop lies strictly inside the unit circle.
    pub stable: bool,
    /// The spectral radius `ρ` of the loop (dimensionless); `∞` when the
    /// set-up overflowed (reported unstable).
    pub spectral_radius: T,
    /// How it was computed.
    pub method: Method,
}

impl<T: Real> Certificate<T> {
    /// The stability margin `1 − ρ`: positive when stable; the per-step
    /// decay of the slowest mode.
    pub fn margin(&self) -> T {
        T::one() - self.spectral_radius
    }
}

/// The largest stable value of one setting, the others fixed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StableLimit<T> {
    /// Unstable at every value tried, down to the smallest.
    Unstable,
    /// Stable at this value and (by bisection, to about `√ε` relative)
    /// unstable just above it.
    UpTo(T),
    /// Stable at every value tried, up to `2¹²⁸` times the current one.
    Unbounded,
}

/// A [`Certificate`] and how far each setting may move before the loop
/// loses stability (the others fixed), found by bisection on the
/// certificate from the current setting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityReport<T> {
    /// The certificate at the current settings.
    pub certificate: Certificate<T>,
    /// The largest stable `max_k η_k` (1/m²), the ratios between edges kept
    /// (for uniform gains: the largest stable `η`).
    pub max_eta: StableLimit<T>,
    /// The largest stable cut-off `ω_c` (rad/s) of a filtered source at its
    /// period; [`StableLimit::Unbounded`] when the raw difference is stable.
    /// `None` for the measured and exact sources.
    pub max_cutoff: Option<StableLimit<T>>,
    /// The largest stable loop period (s), a filter re-made at that period
    /// with its cut-off (or raw), the lag time constant kept.
    pub max_period: StableLimit<T>,
}

/// `G = 2 R_F R_Fᵀ` (m²) in its first `m` rows and columns, zero beyond.
#[derive(Clone, Debug)]
pub(crate) struct EdgeGram<T: Real, const E: usize> {
    g: SMatrix<T, E, E>,
    m: usize,
}

impl<T: Real, const E: usize> EdgeGram<T, E> {
    /// From `dot(v, a, b) = (x_v − x_a)·(x_v − x_b)` (m²), summed over the
    /// follower ends `v` that two edges share; `None` when `dot` is.
    fn build<const N: usize>(
        graph: &Graph<N, E>,
        follower: impl Fn(usize) -> bool,
        dot: impl Fn(usize, usize, usize) -> Option<T>,
    ) -> Option<Self> {
        let edges = graph.edges();
        let mut g = SMatrix::<T, E, E>::zeros();
        let two: T = c(2.0);
        for (k, ek) in edges.iter().enumerate() {
            for (l, el) in edges.iter().enumerate().skip(k) {
                let mut s = T::zero();
                for v in [ek.i, ek.j] {
                    if let (true, Some(a), Some(b)) = (follower(v), ek.other(v), el.other(v)) {
                        s += dot(v, a, b)?;
                    }
                }
                // `k, l < |E| ≤ E`: both entries exist.
                for at in [(k, l), (l, k)] {
                    if let Some(x) = g.get_mut(at) {
                        *x = two * s;
                    }
                }
            }
        }
        Some(Self {
            g,
            m: edges.len(),
        })
    }

    /// At the realisation `x`.
    pub(crate) fn at<const D: usize, const N: usize>(
        graph: &Graph<N, E>,
        follower: impl Fn(usize) -> bool,
        x: &[SVector<T, D>],
    ) -> Self {
        let zero = SVector::<T, D>::zeros();
        let p = |i: usize| x.get(i).copied().unwrap_or(zero);
        let dot = |v, a, b| Some((p(v) - p(a)).dot(&(p(v) - p(b))));
        match Self::build(graph, follower, dot) {
            Some(g) => g,
            None => Self {
                g: SMatrix::zeros(),
                m: 0,
            },
        }
    }

    /// From the squared distances `d2` alone, by the law of cosines
    /// `(x_v − x_a)·(x_v − x_b) = (d_va² + d_vb² − d_ab²)/2`: `None` unless
    /// every two edges at an agent close a triangle of the graph (so that
    /// `d_ab` is prescribed).
    pub(crate) fn from_distances<const N: usize>(
        graph: &Graph<N, E>,
        follower: impl Fn(usize) -> bool,
        d2: &[T],
    ) -> Option<Self> {
        let sq = |i: usize, j: usize| {
            if i == j {
                Some(T::zero())
            } else {
                graph.edge_between(i, j).and_then(|k| d2.get(k).copied())
            }
        };
        let dot = |v, a, b| Some((sq(v, a)? + sq(v, b)? - sq(a, b)?) * c(0.5));
        Self::build(graph, follower, dot)
    }

    /// The eigenvalues `μ` of `G`, ascending, in `out[..m]`.
    fn eigenvalues<'a>(&self, out: &'a mut [[T; E]; E]) -> &'a [T] {
        let m = self.m;
        let mut a = Square::new(m, out.as_flattened_mut());
        for r in 0..m {
            for s in 0..m {
                a.set(r, s, self.g.get((r, s)).copied().unwrap_or(T::zero()));
            }
        }
        symmetric_eigenvalues(m, a.into_slice())
    }
}

/// The gains: uniform, or per edge (in edge-label order).
#[derive(Clone, Copy, Debug)]
pub(crate) enum Gains<'a, T> {
    Uniform { delta: T, eta: T },
    PerEdge { delta: &'a [T], eta: &'a [T] },
}

impl<'a, T: Real> Gains<'a, T> {
    /// Uniform when every `δ_k` and every `η_k` is the same.
    pub(crate) fn of(delta: &'a [T], eta: &'a [T]) -> Self {
        match (delta.first(), eta.first()) {
            (Some(&d), Some(&h))
                if delta.iter().all(|&v| v == d) && eta.iter().all(|&v| v == h) =>
            {
                Self::Uniform { delta: d, eta: h }
            }
            _ => Self::PerEdge { delta, eta },
        }
    }
}

/// The certificate of `gains` on `gram` for the loop `lp`.
pub(crate) fn certify_gram<T: Real, const E: usize>(
    gram: &EdgeGram<T, E>,
    gains: Gains<'_, T>,
    lp: &SampledLoop<T>,
) -> Certificate<T> {
    let model = lp.model();
    let (stable, rho, method) = match gains {
        Gains::Uniform { delta, eta } => modal(gram, &model, delta, eta),
        Gains::PerEdge { delta, eta } => full_map(gram, &model, delta, eta),
    };
    if rho.finite() {
        Certificate {
            stable,
            spectral_radius: rho,
            method,
        }
    } else {
        Certificate {
            stable: false,
            spectral_radius: T::one() / T::zero(),
            method,
        }
    }
}

/// A polynomial `p_0 + p_1 z + p_2 z² + p_3 z³`.
type Poly<T> = [T; 4];

/// The characteristic polynomial of mode `μ`: `(z − 1)(z − 1 + β) D(z) +
/// T z β N(z)` for the controller `N/D` of the rate source.
fn mode_poly<T: Real>(m: &Model<T>, delta: T, eta: T, mu: T) -> Poly<T> {
    let (t, b) = (m.t, m.beta);
    let one = T::one();
    let two: T = c(2.0);
    let zero = T::zero();
    // (z − 1)(z − 1 + β) = z² + (β − 2) z + (1 − β).
    let plant = [one - b, b - two, one];
    let (dm, hm) = (delta * mu, eta * mu);
    match m.rate {
        // N = δμ + ημ (z − 1)/(T z), D = 1 (times T z, divided by T z).
        Rate::Measured => [plant[0] - b * hm, plant[1] + b * (t * dm + hm), one, zero],
        // N = δμ / (1 + ημ), D = 1.
        Rate::Exact => {
            let k = dm / (one + hm);
            [plant[0], plant[1] + t * b * k, one, zero]
        }
        // N = δμ (z − 1 + α) + ημ g (z − 1), D = z − 1 + α.
        Rate::Filtered { a, g } => {
            let am = a - one;
            [
                plant[0] * am,
                plant[0] + plant[1] * am + t * b * (dm * am - hm * g),
                plant[1] + am + t * b * (dm + hm * g),
                one,
            ]
        }
    }
}

/// The index of the highest nonzero coefficient (0 for a constant).
fn degree<T: Real>(p: &Poly<T>) -> usize {
    p.iter().rposition(|&v| v != T::zero()).unwrap_or(0)
}

/// Schur–Cohn: are all roots of `p` strictly inside the unit circle?
/// `p` has all its roots inside iff `|p_0| < |p_n|` and the degree-`(n−1)`
/// polynomial `(p_n p(z) − p_0 p*(z)) / (p_n z)` (`p*` reversed) has too.
/// NaN coefficients give `false`.
fn schur_stable<T: Real>(p: &Poly<T>) -> bool {
    let mut q = *p;
    let mut n = degree(&q);
    while n > 0 {
        // Coefficients beyond the degree are zero, and so beyond the array.
        let at = |i: usize| q.get(i).copied().unwrap_or(T::zero());
        let k = q[0] / at(n);
        if !k.finite() || k.abs() >= T::one() {
            return false;
        }
        let mut r = [T::zero(); 4];
        for (i, ri) in r.iter_mut().enumerate().take(n) {
            *ri = at(i + 1) - k * at(n - 1 - i);
        }
        q = r;
        n -= 1;
    }
    true
}

/// The largest root modulus of `p`: bisection on `r`, where all roots have
/// modulus `< r` iff `p(r z)` passes [`schur_stable`]; the start is
/// Cauchy's bound `1 + max |p_i / p_n|`.
fn poly_radius<T: Real>(p: &Poly<T>) -> T {
    let n = degree(p);
    if n == 0 {
        return T::zero();
    }
    let hi0 = p[..n]
        .iter()
        .fold(T::zero(), |m, &v| m.max((v / p[n]).abs()))
        + T::one();
    if !hi0.finite() {
        return hi0;
    }
    let (mut lo, mut hi) = (T::zero(), hi0);
    for _ in 0..200 {
        let mid = (lo + hi) * c(0.5);
        if mid <= lo || mid >= hi {
            break;
        }
        let mut q = *p;
        let mut s = T::one();
        for qi in q.iter_mut() {
            *qi *= s;
            s *= mid;
        }
        if schur_stable(&q) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Uniform gains: every mode `μ > tol` of `G`, where `tol = 64 m ε μ_max`
/// is the rounding of the eigenvalue routine (smaller eigenvalues are the
/// self-stresses, zero in exact arithmetic; a genuine mode that small is
/// slow but stable for every source). With self-stresses, a filtered
/// source also keeps filter memory that decays by `1 − α` per step.
fn modal<T: Real, const E: usize>(
    gram: &EdgeGram<T, E>,
    model: &Model<T>,
    delta: T,
    eta: T,
) -> (bool, T, Method) {
    let mut ws = [[T::zero(); E]; E];
    let eig = gram.eigenvalues(&mut ws);
    let mu_max = eig.last().copied().unwrap_or(T::zero());
    let tol = c::<T>(64.0) * T::of_f64(gram.m as f64) * T::EPSILON * mu_max;
    let (mut stable, mut rho, mut modes) = (true, T::zero(), 0);
    for &mu in eig.iter().filter(|&&mu| mu > tol) {
        let p = mode_poly(model, delta, eta, mu);
        stable &= schur_stable(&p);
        rho = rho.max(poly_radius(&p));
        modes += 1;
    }
    if let (true, Rate::Filtered { a, .. }) = (modes < gram.m, model.rate) {
        rho = rho.max(T::one() - a);
    }
    (stable, rho, Method::Modal { modes })
}

/// The full map on `(e, s, ζ)`: a `3 × 3` block matrix of `E × E` blocks,
/// live in the first `m` rows and columns of each block (zero beyond), so
/// that its products cost `O(m³)` for the `m` edges of the graph, not for
/// the capacity `E`.
#[derive(Clone)]
struct FullMap<T: Real, const E: usize> {
    blocks: [[SMatrix<T, E, E>; 3]; 3],
    m: usize,
}

impl<T: Real, const E: usize> FullMap<T, E> {
    fn zeros(m: usize) -> Self {
        Self {
            blocks: [[SMatrix::zeros(); 3]; 3],
            m,
        }
    }

    /// `‖A‖_F²`.
    fn frob2(&self) -> T {
        let mut s = T::zero();
        for b in self.blocks.iter().flatten() {
            let mut sb = T::zero();
            for c in 0..self.m {
                for r in 0..self.m {
                    let v = b.get((r, c)).copied().unwrap_or(T::zero());
                    sb += v * v;
                }
            }
            s += sb;
        }
        s
    }

    /// `A ← k A`.
    fn scale(&mut self, k: T) {
        for b in self.blocks.iter_mut().flatten() {
            for c in 0..self.m {
                for r in 0..self.m {
                    if let Some(v) = b.get_mut((r, c)) {
                        *v *= k;
                    }
                }
            }
        }
    }

    /// `out ← A²`: block `(i, j)` is `Σ_k A_ik A_kj`, each product over the
    /// live `m × m` (entries read by `get`: `m ≤ E`).
    fn square_into(&self, out: &mut Self) {
        let m = self.m;
        let at = |b: &SMatrix<T, E, E>, r: usize, c: usize| {
            b.get((r, c)).copied().unwrap_or(T::zero())
        };
        for (a_row, out_row) in self.blocks.iter().zip(out.blocks.iter_mut()) {
            for (j, o) in out_row.iter_mut().enumerate() {
                for r in 0..m {
                    for c in 0..m {
                        let mut s = T::zero();
                        let column = self.blocks.iter().filter_map(|row_k| row_k.get(j));
                        for (a_ik, a_kj) in a_row.iter().zip(column) {
                            let mut p = T::zero();
                            for l in 0..m {
                                p += at(a_ik, r, l) * at(a_kj, l, c);
                            }
                            s += p;
                        }
                        if let Some(x) = o.get_mut((r, c)) {
                            *x = s;
                        }
                    }
                }
            }
        }
    }
}

/// Per-edge gains: the full map and its spectral radius (Gelfand).
fn full_map<T: Real, const E: usize>(
    gram: &EdgeGram<T, E>,
    model: &Model<T>,
    delta: &[T],
    eta: &[T],
) -> (bool, T, Method) {
    let a = match build_map(gram, model, delta, eta) {
        Some(a) => a,
        None => return (false, T::one() / T::zero(), Method::FullMap),
    };
    let rho = gelfand(a);
    (rho < T::one(), rho, Method::FullMap)
}

/// The map `(e, s, ζ) ↦ (e⁺, s⁺, ζ⁺)` of the module docs, with the neutral
/// directions `P` (the kernel of `G`, which no `e = 2R_F δx` reaches)
/// mapped to zero: `e⁺ = (I − P) e + T ζ⁺`, `ζ⁺ = (1 − β)(I − P) ζ + β ν`,
/// `s⁺ = f_e e + f_s s`. The gains are diagonal, so each term of
/// `ν = −K (c_e ∘ e) − G (c_s ∘ s) − G (c_z ∘ ζ)` scales the columns of `K`
/// or `G`:
///
/// | source | `K` | `c_e` | `c_s` | `c_z` | `f_e` | `f_s` |
/// |---|---|---|---|---|---|---|
/// | measured | `G` | `δ` | 0 | `η` | 0 | 0 |
/// | filtered (`α`, `g = α/T_f`) | `G` | `δ + g η` | `η` | 0 | `−α g` | `1 − α` |
/// | exact | `G (I + HG)⁻¹` | `δ` | 0 | 0 | 0 | 0 |
///
/// `None` when `I + HG` (exact source) is not invertible in the type.
fn build_map<T: Real, const E: usize>(
    gram: &EdgeGram<T, E>,
    model: &Model<T>,
    delta: &[T],
    eta: &[T],
) -> Option<FullMap<T, E>> {
    let (t, b, m) = (model.t, model.beta, gram.m);
    let (zero, one) = (T::zero(), T::one());
    let gain = |v: &[T], k: usize| v.get(k).copied().unwrap_or(zero);
    let g = &gram.g;
    let (k, f_e, f_s) = match model.rate {
        Rate::Measured => (*g, zero, zero),
        Rate::Filtered { a, g: ag } => (*g, -(a * ag), one - a),
        Rate::Exact => {
            // `I + HG`, padded with the identity beyond m so that it stays
            // invertible.
            let s = SMatrix::<T, E, E>::from_fn(|r, c| {
                let i = if r == c { one } else { zero };
                let g_rc = g.get((r, c)).copied().unwrap_or(zero);
                i + if r < m { gain(eta, r) * g_rc } else { zero }
            });
            (g * s.try_inverse()?, zero, zero)
        }
    };
    // (c_e, c_s, c_z) of column `l`.
    let scales = |l: usize| {
        let (d, h) = (gain(delta, l), gain(eta, l));
        match model.rate {
            Rate::Measured => [d, zero, h],
            Rate::Filtered { g: ag, .. } => [d + h * ag, h, zero],
            Rate::Exact => [d, zero, zero],
        }
    };
    let p = ker_projector(gram);
    let entry = |x: &SMatrix<T, E, E>, r: usize, c: usize| {
        x.get((r, c)).copied().unwrap_or(zero)
    };
    let mut a = FullMap::<T, E>::zeros(m);
    for r in 0..m {
        for c in 0..m {
            let [c_e, c_s, c_z] = scales(c);
            let keep = if r == c { one } else { zero } - entry(&p, r, c);
            let g_rc = entry(g, r, c);
            let nu = [-(entry(&k, r, c) * c_e), -(g_rc * c_s), -(g_rc * c_z)];
            let z_row = [nu[0] * b, nu[1] * b, keep * (one - b) + nu[2] * b];
            let e_row = [keep + z_row[0] * t, z_row[1] * t, z_row[2] * t];
            let s_row = if r == c { [f_e, f_s, zero] } else { [zero; 3] };
            for (row, values) in a.blocks.iter_mut().zip([e_row, s_row, z_row]) {
                for (block, v) in row.iter_mut().zip(values) {
                    if let Some(x) = block.get_mut((r, c)) {
                        *x = v;
                    }
                }
            }
        }
    }
    Some(a)
}

/// The orthogonal projector onto the kernel of `G` (within the first `m`
/// coordinates): `I − QQᵀ`, `Q` an orthonormal basis of the range of `G`
/// from Gram–Schmidt on its columns (orthogonalised twice), a column
/// counting as dependent when its remainder is below `RANK_TOL` of the
/// largest column.
fn ker_projector<T: Real, const E: usize>(gram: &EdgeGram<T, E>) -> SMatrix<T, E, E> {
    let m = gram.m;
    let mut q = SMatrix::<T, E, E>::zeros();
    let mut rank = 0;
    let columns = || gram.g.column_iter().take(m);
    let scale = columns().fold(T::zero(), |s, g_k| s.max(g_k.norm_squared()));
    let tol2 = scale * T::RANK_TOL * T::RANK_TOL;
    for g_k in columns() {
        // Copied rather than `into_owned`, which fills from an iterator
        // and keeps a panic for one that ends early.
        let mut v = SVector::<T, E>::zeros();
        v.copy_from(&g_k);
        for _ in 0..2 {
            for qr in q.column_iter().take(rank) {
                v -= qr * qr.dot(&v);
            }
        }
        let n2 = v.norm_squared();
        // `rank ≤ k < m ≤ E`: the column exists.
        if let (true, Some(mut q_rank)) = (n2 > tol2 && scale > T::zero(), q.column_iter_mut().nth(rank)) {
            q_rank.copy_from(&(v / sqrt(n2)));
            rank += 1;
        }
    }
    let mut p = SMatrix::<T, E, E>::from_fn(|i, j| if i == j && i < m { T::one() } else { T::zero() });
    for qr in q.column_iter().take(rank) {
        p -= qr * qr.transpose();
    }
    p
}

/// Gelfand's formula by repeated squaring: after `j` squarings of `A`
/// (rescaled to unit norm each time, the scales `s_i` kept), the estimate is
/// `‖A^{2^j}‖_F^{1/2^j} = ‖A‖ · Π_i s_i^{1/2^i}`, an upper bound on `ρ`
/// that converges to it.
fn gelfand<T: Real, const E: usize>(mut a: FullMap<T, E>) -> T {
    let n0 = sqrt(a.frob2());
    if n0 <= T::zero() || !n0.finite() {
        return n0;
    }
    a.scale(T::one() / n0);
    let squarings = if T::EPSILON < c(1e-10) { 40 } else { 24 };
    let mut est = n0;
    let mut b = a.clone();
    for j in 0..squarings {
        a.square_into(&mut b);
        let s = sqrt(b.frob2());
        if s <= T::zero() {
            // Nilpotent to the type's precision.
            return T::zero();
        }
        if !s.finite() {
            return s;
        }
        b.scale(T::one() / s);
        let mut f = s;
        for _ in 0..=j {
            f = sqrt(f);
        }
        est *= f;
        core::mem::swap(&mut a, &mut b);
    }
    est
}

/// The largest stable value of a setting `x > 0` (or `x ≥ 0` when
/// `zero_allowed`), from the current value `start`: doubling or halving to a
/// bracket, then bisection to `√ε` relative.
pub(crate) fn largest_stable<T: Real>(
    start: T,
    zero_allowed: bool,
    mut stable: impl FnMut(T) -> bool,
) -> StableLimit<T> {
    let two: T = c(2.0);
    let (mut lo, mut hi);
    if stable(start) {
        lo = start;
        hi = if start > T::zero() { start * two } else { T::one() };
        let mut n = 0;
        while stable(hi) {
            lo = hi;
            hi *= two;
            n += 1;
            if n >= 128 || !hi.finite() {
                return StableLimit::Unbounded;
            }
        }
    } else {
        hi = start;
        lo = start * c(0.5);
        let mut n = 0;
        while !stable(lo) {
            hi = lo;
            lo *= c(0.5);
            n += 1;
            if n >= 128 || lo <= T::zero() {
                return if zero_allowed && stable(T::zero()) {
                    bisect(T::zero(), hi, stable)
                } else {
                    StableLimit::Unstable
                };
            }
        }
    }
    bisect(lo, hi, stable)
}

/// Bisection between a stable `lo` and an unstable `hi`.
fn bisect<T: Real>(mut lo: T, mut hi: T, mut stable: impl FnMut(T) -> bool) -> StableLimit<T> {
    let tol = sqrt(T::EPSILON);
    for _ in 0..100 {
        if hi - lo <= tol * hi {
            break;
        }
        let mid = (lo + hi) * c(0.5);
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    StableLimit::UpTo(lo)
}

/// [`StabilityReport`] of `gains` on `gram` for the loop `lp`.
pub(crate) fn report_gram<T: Real, const E: usize>(
    gram: &EdgeGram<T, E>,
    delta: &[T],
    eta: &[T],
    lp: &SampledLoop<T>,
) -> StabilityReport<T> {
    let certificate = certify_gram(gram, Gains::of(delta, eta), lp);
    let eta_max = eta.iter().fold(T::zero(), |m, &v| m.max(v));
    let max_eta = {
        let mut scaled = [T::zero(); E];
        largest_stable(eta_max, true, |h| {
            for (s, &v) in scaled.iter_mut().zip(eta) {
                *s = if eta_max > T::zero() { v / eta_max * h } else { h };
            }
            let gains = Gains::of(delta, &scaled[..eta.len()]);
            certify_gram(gram, gains, lp).stable
        })
    };
    let gains = Gains::of(delta, eta);
    let with = |rate: RateSource<T>, period: T| -> bool {
        match SampledLoop::try_new(period, rate).and_then(|l| l.with_actuator_lag(lp.lag)) {
            Ok(l) => certify_gram(gram, gains, &l).stable,
            Err(_) => false,
        }
    };
    let max_cutoff = match lp.rate {
        RateSource::Filtered(f) => {
            let tf = f.period();
            let raw = DifferenceFilter::raw(tf).map(RateSource::Filtered);
            Some(if raw.is_ok_and(|r| with(r, lp.period)) {
                StableLimit::Unbounded
            } else {
                let start = f.cutoff().unwrap_or(T::one() / tf);
                largest_stable(start, false, |w| {
                    DifferenceFilter::try_new(tf, w).is_ok_and(|f| with(RateSource::Filtered(f), lp.period))
                })
            })
        }
        RateSource::Measured | RateSource::Exact(_) => None,
    };
    let max_period = largest_stable(lp.period, false, |p| match lp.rate {
        RateSource::Filtered(f) => {
            let remade = match f.cutoff() {
                Some(w) => DifferenceFilter::try_new(p, w),
                None => DifferenceFilter::raw(p),
            };
            remade.is_ok_and(|f| with(RateSource::Filtered(f), p))
        }
        r => with(r, p),
    });
    StabilityReport {
        certificate,
        max_eta,
        max_cutoff,
        max_period,
    }
}

impl<T: Real, const N: usize, const E: usize> ModifiedLaw<T, N, E> {
    /// The leaders as a predicate: `true` for a follower.
    fn follower(&self) -> impl Fn(usize) -> bool + '_ {
        |i| !self.gradient().leader_set().contains(i)
    }

    /// The edge Gram from the prescribed distances, when they determine it.
    fn gram_from_distances(&self) -> Result<EdgeGram<T, E>, LawError> {
        let f = self.formation();
        EdgeGram::from_distances(f.graph(), self.follower(), f.distances_squared())
            .ok_or(LawError::RealisationNeeded)
    }

    /// The edge Gram at `x_star`, checked.
    fn gram_at<const D: usize>(&self, x_star: &[SVector<T, D>]) -> Result<EdgeGram<T, E>, LawError> {
        let n = self.formation().graph().agent_count();
        check_positions(n, x_star)?;
        Ok(EdgeGram::at(self.formation().graph(), self.follower(), x_star))
    }

    /// The stability certificate of this law run every `period` seconds
    /// with its own rate source, on ideal single integrators, leaders held
    /// still: the check a loop that runs the law at `period` should make
    /// at set-up. The shape comes from the prescribed distances.
    ///
    /// # Errors
    /// [`LawError::InvalidParameter`] (`"period"`);
    /// [`LawError::RealisationNeeded`] when the distances do not determine
    /// the linearisation (some two edges at an agent do not close a
    /// triangle of the graph): use [`ModifiedLaw::certify_at`].
    pub fn certify(&self, period: T) -> Result<Certificate<T>, LawError> {
        self.certify_loop(&SampledLoop::try_new(period, self.rate())?)
    }

    /// [`ModifiedLaw::certify`] for the loop `lp` (period, rate source,
    /// actuator lag).
    ///
    /// # Errors
    /// [`LawError::RealisationNeeded`], as [`ModifiedLaw::certify`].
    pub fn certify_loop(&self, lp: &SampledLoop<T>) -> Result<Certificate<T>, LawError> {
        let gram = self.gram_from_distances()?;
        Ok(certify_gram(&gram, Gains::of(self.delta(), self.eta()), lp))
    }

    /// The certificate of the loop `lp` linearised at the realisation
    /// `x_star` (m) of the shape, e.g. the reference configuration the
    /// distances came from. `O(|E|³)` (per-edge gains: times the squarings
    /// of Gelfand's formula): a set-up call.
    ///
    /// # Errors
    /// [`LawError::Framework`] ([`PositionCount`](crate::framework::FrameworkError::PositionCount),
    /// [`NonFinitePosition`](crate::framework::FrameworkError::NonFinitePosition)).
    pub fn certify_at<const D: usize>(
        &self,
        lp: &SampledLoop<T>,
        x_star: &[SVector<T, D>],
    ) -> Result<Certificate<T>, LawError> {
        let gram = self.gram_at(x_star)?;
        Ok(certify_gram(&gram, Gains::of(self.delta(), self.eta()), lp))
    }

    /// [`ModifiedLaw::certify_at`] and the largest stable `η`, cut-off and
    /// period ([`StabilityReport`]), each by bisection on the certificate
    /// (about a hundred certificates: a design-time call).
    ///
    /// # Errors
    /// As [`ModifiedLaw::certify_at`].
    pub fn stability_report<const D: usize>(
        &self,
        lp: &SampledLoop<T>,
        x_star: &[SVector<T, D>],
    ) -> Result<StabilityReport<T>, LawError> {
        let gram = self.gram_at(x_star)?;
        Ok(report_gram(&gram, self.delta(), self.eta(), lp))
    }
}

impl<T: Real, const N: usize, const E: usize> ModifiedLaw<T, N, E> {
    /// The construction check: a filtered source not opted out must give a
    /// loop that is stable at the filter's period (see
    /// [`ModifiedLaw::try_new`]).
    pub(crate) fn refuse_unstable(self) -> Result<Self, LawError> {
        match self.rate() {
            RateSource::Filtered(f) if !f.unstable_allowed() => {
                FormationLaw::<T, 1>::check_sampled(&self, f.period())?;
                Ok(self)
            }
            _ => Ok(self),
        }
    }
}

/// The check behind [`FormationLaw::check_sampled`]: the certificate from
/// the distances when they determine the linearisation. Otherwise, for
/// uniform gains without lag, a bound that holds at every realisation:
/// `μ_max ≥ max_k G_kk = 2 f_k d_k²` (`f_k` the follower ends of edge `k`),
/// and the stable modes of such a loop form an interval `0 < μ < μ*`
/// (`docs/design.md#the-sampled-law-9`), so a mode
/// unstable at that bound is unstable at every realisation.
pub(crate) fn refuse_unstable<T: Real, const N: usize, const E: usize>(
    formation: &Formation<T, N, E>,
    follower: impl Fn(usize) -> bool,
    delta: &[T],
    eta: &[T],
    lp: &SampledLoop<T>,
) -> Result<(), LawError> {
    let gains = Gains::of(delta, eta);
    let d2 = formation.distances_squared();
    let rho = match EdgeGram::from_distances(formation.graph(), &follower, d2) {
        Some(gram) => {
            let cert = certify_gram(&gram, gains, lp);
            (!cert.stable).then_some(cert.spectral_radius)
        }
        None => match gains {
            Gains::Uniform { delta, eta } if lp.lag == T::zero() => {
                let edges = formation.graph().edges().iter().zip(d2);
                let mu = edges.fold(T::zero(), |m, (e, &d2k)| {
                    let ends = [e.i, e.j].iter().filter(|&&v| follower(v)).count();
                    m.max(c::<T>(2.0) * T::of_f64(ends as f64) * d2k)
                });
                let p = mode_poly(&lp.model(), delta, eta, mu);
                (mu > T::zero() && !schur_stable(&p)).then(|| poly_radius(&p))
            }
            _ => None,
        },
    };
    match rho {
        Some(rho) => Err(LawError::Unstable {
            spectral_radius: Value::of(rho),
        }),
        None => Ok(()),
    }
}
