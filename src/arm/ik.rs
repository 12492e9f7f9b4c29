//! Inverse kinematics: analytic (every branch) for the presets, damped least
//! squares for any chain.

use heapless::Vec;
use nalgebra::{Matrix3, Vector3};

use super::presets::{CartesianDims, CylindricalDims, ElbowDims, ScaraDims, SphericalDims};
use super::{Arm3, ArmError, JointKind, Kinematics, RateOptions, singular_values};
use crate::Real;
use crate::math::{atan2, c, dls_solve, norm, solve_scaled, sqrt};

/// Every analytic inverse-kinematics branch for one target (at most 4).
///
/// Branch order per preset: elbow — (shoulder front, back) × (elbow with
/// `q3 ≥ 0`, `q3 < 0`); SCARA — `q2 ≥ 0`, `q2 < 0`; spherical — (`ρ ≥ 0`,
/// `ρ < 0`) × (`q3 ≥ 0`, `q3 < 0`); cylindrical — `q3 ≥ 0`, `q3 < 0`;
/// Cartesian — the one solution. Coinciding branches (on a workspace
/// boundary) are listed once; branches outside the joint limits are dropped.
///
/// On a singular target a joint can be free (a continuum of solutions, e.g.
/// the wrist over the base axis leaves `q1` free): [`IkSolutions::free_joint`]
/// names the first such joint and the listed solutions set it to 0 (or the
/// value nearest 0 within its limits).
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolutions<T> {
    sols: Vec<Vector3<T>, 4>,
    free: Option<usize>,
}

impl<T: Real> IkSolutions<T> {
    fn new() -> Self {
        Self {
            sols: Vec::new(),
            free: None,
        }
    }

    fn push(&mut self, q: Vector3<T>) {
        // At most 4 pushes per preset by construction; a full list drops.
        let _ = self.sols.push(q);
    }

    /// The solutions.
    pub fn as_slice(&self) -> &[Vector3<T>] {
        &self.sols
    }

    /// Number of solutions.
    pub fn len(&self) -> usize {
        self.sols.len()
    }

    /// `true` when there is no solution (never returned by [`Arm3::ik`],
    /// which reports an error instead).
    pub fn is_empty(&self) -> bool {
        self.sols.is_empty()
    }

    /// Iterates over the solutions.
    pub fn iter(&self) -> core::slice::Iter<'_, Vector3<T>> {
        self.sols.iter()
    }

    /// The first joint left free by a singular target (`0`-based), if any.
    pub fn free_joint(&self) -> Option<usize> {
        self.free
    }

    /// The solution nearest `q_ref` in the Euclidean joint norm.
    pub fn nearest(&self, q_ref: &Vector3<T>) -> Option<Vector3<T>> {
        let mut best: Option<(T, Vector3<T>)> = None;
        for q in &self.sols {
            let d = (q - q_ref).norm_squared();
            let better = match best {
                None => true,
                Some((bd, _)) => d < bd,
            };
            if better {
                best = Some((d, *q));
            }
        }
        best.map(|b| b.1)
    }
}

/// Options of the damped-least-squares IK ([`Arm3::ik_dls`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DlsOptions<T> {
    /// Position tolerance `|p(q) − target| ≤ tol` (m), `> 0`.
    pub tol: T,
    /// Budget of steps tried (accepted, rejected or escapes), `≥ 1`.
    pub max_iter: u32,
    /// Step cap: `max_i |Δq_i| ≤ max_step` per iteration (rad or m), `> 0`.
    pub max_step: T,
    /// Damping law (same as resolved rate).
    pub damping: RateOptions<T>,
}

impl<T: Real> Default for DlsOptions<T> {
    /// `tol = 1e-5` m (f64) or `1e-4` m (f32, its resolution at 1 m is
    /// ~1e-7 m but the iteration stalls earlier), `max_iter = 200`,
    /// `max_step = 0.3`, default damping.
    fn default() -> Self {
        let tol = if T::EPSILON > c(1e-10) { 1e-4 } else { 1e-5 };
        Self {
            tol: c(tol),
            max_iter: 200,
            max_step: c(0.3),
            damping: RateOptions::default(),
        }
    }
}

impl<T: Real> DlsOptions<T> {
    fn validate(&self) -> Result<(), ArmError> {
        if !(self.tol.finite() && self.tol > T::zero()) {
            return Err(ArmError::InvalidParameter {
                name: "tol",
                limit: "finite and > 0",
            });
        }
        if self.max_iter == 0 {
            return Err(ArmError::InvalidParameter {
                name: "max_iter",
                limit: ">= 1",
            });
        }
        if !(self.max_step.finite() && self.max_step > T::zero()) {
            return Err(ArmError::InvalidParameter {
                name: "max_step",
                limit: "finite and > 0",
            });
        }
        self.damping.validate()
    }
}

/// A converged damped-least-squares solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DlsSolution<T> {
    /// Joint values, within the joint limits.
    pub q: Vector3<T>,
    /// Steps tried (accepted, rejected or escapes).
    pub iterations: u32,
    /// Final `|p(q) − target|` (m), `≤ tol`.
    pub residual: T,
}

/// Accepted steps in a row lowering the residual by less than a relative
/// `1e-6` after which damped least squares is at a stationary point.
const STALL_ITERS: u32 = 10;

/// Rejected steps in a row after which damped least squares is at a
/// stationary point.
const REJECTS: u32 = 6;

/// Escapes from stationary points before [`ArmError::LocalMinimum`] (see
/// `escape`).
const ESCAPES: u32 = 3;

/// Wraps an angle into `(−π, π]`.
fn wrap<T: Real>(a: T) -> T {
    let two_pi = T::two_pi();
    if a > T::pi() {
        a - two_pi
    } else if a <= -T::pi() {
        a + two_pi
    } else {
        a
    }
}

/// Reachability slack on cosines: `|cos| ≤ 1 + slack` counts as reachable.
fn slack<T: Real>() -> T {
    sqrt(T::EPSILON) * c(4.0)
}

/// `c` clamped to `[−1, 1]` (and snapped to `±1` within `4ε`, so a
/// boundary target gives one merged branch), or `None` when clearly beyond
/// (unreachable).
fn cos_in_range<T: Real>(cv: T) -> Option<T> {
    if !cv.finite() || cv.abs() > T::one() + slack() {
        return None;
    }
    let snap = T::one() - T::EPSILON * c(4.0);
    Some(if cv >= snap {
        T::one()
    } else if cv <= -snap {
        -T::one()
    } else {
        cv
    })
}

/// The two-link planar solution for `(x, y) = a (c_a, s_a) + b (c_ab, s_ab)`:
/// the elbow angles `±acos(...)` (one if stretched/folded) and the matching
/// first angles. Returns `None` when unreachable.
fn planar2<T: Real>(x: T, y: T, a: T, b: T) -> Option<Vec<(T, T), 2>> {
    let cv = cos_in_range((x * x + y * y - a * a - b * b) / (c::<T>(2.0) * a * b))?;
    let s = sqrt(T::one() - cv * cv);
    let mut out = Vec::new();
    for sv in [s, -s] {
        let elbow = atan2(sv, cv);
        let first = wrap(atan2(y, x) - atan2(b * sv, a + b * cv));
        let _ = out.push((first, elbow));
        if s == T::zero() {
            break;
        }
    }
    Some(out)
}

fn tiny<T: Real>(x: T, scale: T) -> bool {
    x.abs() <= T::EPSILON * c(8.0) * scale
}

impl<T: Real> ElbowDims<T> {
    fn ik(&self, p: &Vector3<T>) -> Result<IkSolutions<T>, ArmError> {
        let mut out = IkSolutions::new();
        let rho = sqrt(p.x * p.x + p.y * p.y);
        let h = p.z - self.d1;
        let free = tiny(rho, self.a2 + self.a3);
        if free {
            out.free = Some(0);
        }
        for sigma in [T::one(), -T::one()] {
            let q1 = if free {
                T::zero()
            } else {
                atan2(sigma * p.y, sigma * p.x)
            };
            let r = if free { T::zero() } else { sigma * rho };
            for (q2, q3) in planar2(r, h, self.a2, self.a3).ok_or(ArmError::Unreachable)? {
                out.push(Vector3::new(q1, q2, q3));
            }
            if free {
                break;
            }
        }
        Ok(out)
    }
}

impl<T: Real> ScaraDims<T> {
    fn ik(&self, p: &Vector3<T>) -> Result<IkSolutions<T>, ArmError> {
        let mut out = IkSolutions::new();
        let rho = sqrt(p.x * p.x + p.y * p.y);
        if tiny(rho, self.a1 + self.a2) {
            out.free = Some(0);
        }
        let q3 = self.d1 - p.z;
        for (q1, q2) in planar2(p.x, p.y, self.a1, self.a2).ok_or(ArmError::Unreachable)? {
            out.push(Vector3::new(q1, q2, q3));
        }
        Ok(out)
    }
}

impl<T: Real> SphericalDims<T> {
    fn ik(&self, p: &Vector3<T>) -> Result<IkSolutions<T>, ArmError> {
        let mut out = IkSolutions::new();
        let h = p.z - self.d1;
        let rr = p.x * p.x + p.y * p.y;
        let scale = sqrt(rr) + h.abs() + self.d2.abs();
        let rho2 = rr - self.d2 * self.d2;
        if rho2 < -slack::<T>() * scale * scale {
            return Err(ArmError::Unreachable);
        }
        let rho0 = if rho2 > T::zero() {
            sqrt(rho2)
        } else {
            T::zero()
        };
        let len = sqrt(rho0 * rho0 + h * h);
        let rho_free = tiny(sqrt(rr), scale);
        let len_free = tiny(len, scale);
        if rho_free && !len_free {
            out.free = Some(0);
        } else if len_free {
            out.free = Some(1);
        }
        for sr in [T::one(), -T::one()] {
            let rho = sr * rho0;
            let q1 = if rho_free {
                T::zero()
            } else {
                wrap(atan2(p.y, p.x) - atan2(self.d2, rho))
            };
            for sl in [T::one(), -T::one()] {
                let q2 = if len_free {
                    T::zero()
                } else {
                    atan2(sl * rho, sl * h)
                };
                out.push(Vector3::new(q1, q2, sl * len));
                if len_free {
                    break;
                }
            }
            if rho0 == T::zero() {
                break;
            }
        }
        Ok(out)
    }
}

impl<T: Real> CylindricalDims<T> {
    fn ik(&self, p: &Vector3<T>) -> IkSolutions<T> {
        let mut out = IkSolutions::new();
        let rho = sqrt(p.x * p.x + p.y * p.y);
        let q2 = p.z - self.d1;
        if tiny(rho, rho + q2.abs()) {
            out.free = Some(0);
            out.push(Vector3::new(T::zero(), q2, T::zero()));
            return out;
        }
        out.push(Vector3::new(atan2(-p.x, p.y), q2, rho));
        out.push(Vector3::new(atan2(p.x, -p.y), q2, -rho));
        out
    }
}

impl<T: Real> CartesianDims<T> {
    fn ik(&self, p: &Vector3<T>) -> IkSolutions<T> {
        let mut out = IkSolutions::new();
        let d = p - self.offset;
        out.push(Vector3::new(d.z, d.y, d.x));
        out
    }
}

impl<T: Real> Arm3<T> {
    /// Every analytic IK branch reaching the world point `target` (m), within
    /// the joint limits (see [`IkSolutions`] for the branch order).
    ///
    /// Revolute solutions are computed in `(−π, π]` and shifted by `±2π`
    /// when that brings them inside the limits; prismatic ones must lie in
    /// the limits as they are.
    ///
    /// Errors: [`ArmError::NonFinite`]`("target")`; [`ArmError::Unreachable`]
    /// outside the workspace (a slack of `4√ε` on the cosines accepts points
    /// on the boundary, which are then solved on the boundary);
    /// [`ArmError::OutOfLimits`] when every branch violates a limit;
    /// [`ArmError::NoClosedForm`] for a general DH chain (use
    /// [`Arm3::ik_dls`]). A target farther from the base origin than
    /// [`Arm3::reach`] (plus the boundary slack), or farther than
    /// `√max / 4` (≈ `4.6·10¹⁸` m in `f32`, `3.4·10¹⁵³` m in `f64`, where
    /// the closed forms' squares would overflow), is
    /// [`ArmError::Unreachable`]: every returned joint value is finite.
    pub fn ik(&self, target: &Vector3<T>) -> Result<IkSolutions<T>, ArmError> {
        if !target.iter().all(|x| x.finite()) {
            return Err(ArmError::NonFinite("target"));
        }
        let p = self.world_to_base(target);
        // Beyond the reach bound (with the slack of the boundary test), or
        // so far out that the closed forms' squares would overflow.
        let dist = norm(&p);
        let far = sqrt(T::max_value().unwrap_or(T::one())) * c(0.25);
        if !(dist <= self.reach() * (T::one() + slack::<T>()) + T::MIN_POSITIVE && dist <= far) {
            return Err(ArmError::Unreachable);
        }
        let raw = match self.kinematics() {
            Kinematics::Elbow(k) => k.ik(&p)?,
            Kinematics::Scara(k) => k.ik(&p)?,
            Kinematics::Spherical(k) => k.ik(&p)?,
            Kinematics::Cylindrical(k) => k.ik(&p),
            Kinematics::Cartesian(k) => k.ik(&p),
            Kinematics::Dh(_) => return Err(ArmError::NoClosedForm),
        };
        let kinds = self.kinematics().kinds();
        let lim = self.limits();
        let mut out = IkSolutions::new();
        out.free = raw.free;
        let mut representable = false;
        for q in raw.iter() {
            if !q.iter().all(|x| x.finite()) {
                // The closed form overflowed (a target so far out that, e.g.,
                // x² + y² exceeds the type's range): not a solution.
                continue;
            }
            representable = true;
            let mut fitted = *q;
            let mut ok = true;
            for i in 0..3 {
                let (lo, hi) = (lim.lo[i], lim.hi[i]);
                let inside = |x: T| lo <= x && x <= hi;
                let x = q[i];
                let v = match kinds[i] {
                    JointKind::Prismatic => Some(x),
                    JointKind::Revolute if raw.free == Some(i) => Some(lim.clamp_one(i, x)),
                    JointKind::Revolute => [x, x + T::two_pi(), x - T::two_pi()]
                        .into_iter()
                        .find(|&y| inside(y)),
                };
                match v {
                    Some(y) if inside(y) => fitted[i] = y,
                    _ => ok = false,
                }
            }
            if ok {
                out.push(fitted);
            }
        }
        if !representable {
            return Err(ArmError::Unreachable);
        }
        if out.is_empty() {
            return Err(ArmError::OutOfLimits);
        }
        Ok(out)
    }

    /// The solution nearest `q_ref` (joint norm): the nearest analytic branch
    /// for a preset, damped least squares seeded at `q_ref` (with default
    /// [`DlsOptions`]) for a general chain. Errors as [`Arm3::ik`] and
    /// [`Arm3::ik_dls`].
    pub fn ik_nearest(
        &self,
        target: &Vector3<T>,
        q_ref: &Vector3<T>,
    ) -> Result<Vector3<T>, ArmError> {
        if !q_ref.iter().all(|x| x.finite()) {
            return Err(ArmError::NonFinite("q_ref"));
        }
        match self.ik(target) {
            Ok(s) => s.nearest(q_ref).ok_or(ArmError::OutOfLimits),
            Err(ArmError::NoClosedForm) => self
                .ik_dls(target, q_ref, &DlsOptions::default())
                .map(|s| s.q),
            Err(e) => Err(e),
        }
    }

    /// Damped-least-squares IK for any chain, from `seed`: a
    /// Levenberg–Marquardt iteration on `½|e|²`, `e = target − p(q)` (world
    /// frame), whose residual `|e|` decreases strictly at every accepted step.
    ///
    /// Each iteration tries one step from the current `q`:
    ///
    /// - `Δq = J⁻¹ e` when the damping below is 0, else
    ///   `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e` with
    ///   `λ = max(min(λ_law(σ3), |e|), λ_boost)`: the singular-value law of
    ///   [`RateOptions`], capped by the error norm as in Sugihara's
    ///   error-dependent Levenberg–Marquardt damping (IEEE T-RO 27(5), 2011)
    ///   so reachable targets near a singularity keep Newton's fast
    ///   convergence, and raised by the boost of rejected steps;
    /// - `Δq` is scaled uniformly so that `max_i |Δq_i| ≤ max_step`, and
    ///   `q + Δq` is clamped into the joint limits;
    /// - the step is accepted if it lowers `|e|`. The gain ratio `ρ` (the
    ///   actual decrease of `|e|²` over the decrease the linear model
    ///   `e − J Δq` predicts) tunes the boost: `ρ < 1/4` (or a rejected step)
    ///   raises it to `max(4λ, λ_max, σ1/16)`, so the next step turns towards
    ///   the gradient `Jᵀe` and shrinks; `ρ > 3/4` divides it by 4 (down to
    ///   0). Without this the iteration can ping-pong across a singular
    ///   surface (e.g. a folded SCARA elbow), capped Newton steps barely
    ///   lowering `|e|` for hundreds of iterations.
    ///
    /// The iteration has reached a *stationary point* when 6 steps in a row
    /// are rejected (the last with `λ ≥ 16 σ1`, a gradient step too short to
    /// overshoot), or when 10 accepted steps in a row each lower `|e|` by
    /// less than a relative `1e-6`. A stationary point with `|e| > tol` is a
    /// local minimum (target outside the workspace or the limits) or a saddle
    /// (e.g. the seed is a stretched arm pointing at a closer target, where
    /// `Jᵀe = 0` exactly, or the wrist is over the base axis with `q1`
    /// turned away from the target). The solver then makes at most three
    /// deterministic escape moves, one per stationary point, and carries on
    /// from there: along the null direction of `J` by `max_step / 4`, along it
    /// by `4 max_step` (a free joint such as `q1` above must turn far to act
    /// again), then along `(1, −1, 1)/√3` by `max_step` (also used when `J`
    /// has rank ≤ 1). A fourth stationary point is reported as
    /// [`ArmError::LocalMinimum`].
    ///
    /// `max_iter` bounds the steps tried (accepted, rejected or escapes), so
    /// one call evaluates [`Arm3::fk_jacobian`] at most `max_iter + 1` times
    /// and computes [`singular_values`] at most `max_iter` times. The seed
    /// is clamped into the limits first.
    ///
    /// What is guaranteed: the returned `q` is within the limits with
    /// `|p(q) − target| ≤ tol`. For the elbow and SCARA arms without joint
    /// limits (and any chain whose residual has no spurious local minimum)
    /// every reachable target is solved from every seed, given the budget:
    /// strict descent cannot cycle and every other stationary point is a
    /// saddle that the escapes leave. No such promise holds for a general
    /// chain or under joint limits, where genuine local minima exist.
    ///
    /// Errors: [`ArmError::NonFinite`] (`"target"`, `"seed"`, or
    /// `"iteration"` if `p(seed)` is not finite);
    /// [`ArmError::InvalidParameter`] for bad options;
    /// [`ArmError::Unreachable`] when the target is farther from the base than
    /// [`Arm3::reach`]; [`ArmError::LocalMinimum`] at a stationary point
    /// above `tol` (see above); [`ArmError::NoConvergence`] when the budget
    /// runs out.
    pub fn ik_dls(
        &self,
        target: &Vector3<T>,
        seed: &Vector3<T>,
        opts: &DlsOptions<T>,
    ) -> Result<DlsSolution<T>, ArmError> {
        self.check_dls(target, seed, opts)?;
        let lim = self.limits();
        let mut it = self.iterate_at(lim.clamp(seed), target)?;
        let mut boost = T::zero();
        let mut rejected = 0u32;
        let mut slow = 0u32;
        let mut escapes = 0u32;
        for k in 0..opts.max_iter {
            if it.n <= opts.tol {
                return Ok(it.solution(k));
            }
            if rejected >= REJECTS || slow >= STALL_ITERS {
                // A stationary point above tol: escape, or report it.
                if escapes >= ESCAPES {
                    return Err(ArmError::LocalMinimum { iterations: k });
                }
                let (dir, size) = escape(&it.j, escapes);
                escapes += 1;
                (rejected, slow, boost) = (0, 0, T::zero());
                it = self.iterate_at(lim.clamp(&(it.q + dir * (opts.max_step * size))), target)?;
                continue;
            }
            let (dq, lambda, sigma_max) = dls_step(&it, boost, opts);
            let next = self.trial_at(lim.clamp(&(it.q + dq)), target);
            boost = next_boost(&it, &next, boost, lambda, sigma_max, opts);
            // Accept any decrease (false for NaN).
            if next.n < it.n {
                if next.n > it.n * (T::one() - c(1e-6)) {
                    slow += 1;
                } else {
                    slow = 0;
                }
                rejected = 0;
                it = next;
            } else {
                rejected += 1;
            }
        }
        if it.n <= opts.tol {
            return Ok(it.solution(opts.max_iter));
        }
        Err(ArmError::NoConvergence {
            iterations: opts.max_iter,
        })
    }

    /// The checks of [`Arm3::ik_dls`] before it iterates, in its documented
    /// order: options, target, seed, reach.
    fn check_dls(
        &self,
        target: &Vector3<T>,
        seed: &Vector3<T>,
        opts: &DlsOptions<T>,
    ) -> Result<(), ArmError> {
        opts.validate()?;
        if !target.iter().all(|x| x.finite()) {
            return Err(ArmError::NonFinite("target"));
        }
        if !seed.iter().all(|x| x.finite()) {
            return Err(ArmError::NonFinite("seed"));
        }
        // Scaled norms here and below: a residual whose square underflows
        // is not zero (for an arm of 10⁻³⁰ m links in `f32`, it would report
        // convergence that did not happen).
        let dist = norm(&(target - self.base().translation.vector));
        if dist > self.reach() * (T::one() + slack::<T>()) + opts.tol {
            return Err(ArmError::Unreachable);
        }
        Ok(())
    }

    /// The iterate at `q` (clamped by the caller): its Jacobian and
    /// residual. `Err(NonFinite("iteration"))` when the residual is not
    /// finite.
    fn iterate_at(&self, q: Vector3<T>, target: &Vector3<T>) -> Result<Iterate<T>, ArmError> {
        let it = self.trial_at(q, target);
        if !it.n.finite() {
            return Err(ArmError::NonFinite("iteration"));
        }
        Ok(it)
    }

    /// The iterate at `q`, whatever its residual (a trial step).
    fn trial_at(&self, q: Vector3<T>, target: &Vector3<T>) -> Iterate<T> {
        let (p, j) = self.fk_jacobian(&q);
        let e = target - p;
        Iterate {
            q,
            j,
            e,
            n: norm(&e),
        }
    }
}

/// A point of the damped-least-squares iteration: joint values `q`, the
/// Jacobian there, the residual `e = target − p(q)` and its norm.
struct Iterate<T: Real> {
    q: Vector3<T>,
    j: Matrix3<T>,
    e: Vector3<T>,
    n: T,
}

impl<T: Real> Iterate<T> {
    fn solution(&self, iterations: u32) -> DlsSolution<T> {
        DlsSolution {
            q: self.q,
            iterations,
            residual: self.n,
        }
    }
}

/// The step from `it`: `(Δq, λ, σ_max)`, undamped when the damping law and
/// the boost give `λ = 0` and `J` is invertible, damped least squares
/// otherwise, capped to `max |Δq_i| ≤ max_step`. `λ` is the smaller of the
/// residual and the damping law, raised to the boost.
fn dls_step<T: Real>(it: &Iterate<T>, boost: T, opts: &DlsOptions<T>) -> (Vector3<T>, T, T) {
    let sv = singular_values(&it.j);
    let law = opts.damping.damping(sv.z);
    let mut lambda = if it.n < law { it.n } else { law };
    if lambda < boost {
        lambda = boost;
    }
    let mut dq = if lambda == T::zero() {
        solve_scaled(&it.j, &it.e)
    } else {
        None
    }
    .unwrap_or_else(|| {
        let l = if lambda > T::zero() {
            lambda
        } else {
            opts.damping.lambda_max
        };
        dls_solve(&it.j, &it.e, l)
    });
    let m = dq.amax();
    if m > opts.max_step {
        dq *= opts.max_step / m;
    }
    (dq, lambda, sv.x)
}

/// The boost of the damping after a trial step from `it` to `next`: raised
/// (to at least `4λ`, `λ_max` and `σ_max / 16`) when the step decreased
/// `|e|²` by less than a quarter of what the linear model predicts, lowered
/// fourfold (to zero below `λ_max / 64`) when by more than three quarters.
fn next_boost<T: Real>(
    it: &Iterate<T>,
    next: &Iterate<T>,
    boost: T,
    lambda: T,
    sigma_max: T,
    opts: &DlsOptions<T>,
) -> T {
    let lambda_max = opts.damping.lambda_max;
    // Gain ratio: actual decrease of |e|² over the decrease the linear
    // model predicts for the step taken (after the clamp).
    let jdq = it.j * (next.q - it.q);
    let predicted = jdq.dot(&(it.e * c::<T>(2.0) - jdq));
    let actual = (it.n - next.n) * (it.n + next.n);
    let good = actual > predicted * c(0.25);
    if !good {
        // Poor or no decrease: more damping next time.
        let mut b = lambda * c(4.0);
        if b < lambda_max {
            b = lambda_max;
        }
        let floor = sigma_max * c(1.0 / 16.0);
        if b < floor {
            b = floor;
        }
        b
    } else if actual > predicted * c(0.75) {
        let b = boost / c(4.0);
        if b < lambda_max * c(1.0 / 64.0) {
            T::zero()
        } else {
            b
        }
    } else {
        boost
    }
}

/// Escape number `k` from a stationary point: a unit direction and a size in
/// units of `max_step`.
///
/// 0. The null direction of the rank-deficient `J` (the largest cross
///    product of two rows, orthogonal to the row space), size 1/4: leaves a
///    saddle such as a stretched arm pointing at a closer target.
/// 1. The same direction, size 4: when the null direction is a joint the
///    singularity made ineffective (`q1` with the wrist over the base axis),
///    a small move changes nothing and the iteration falls back; a large one
///    turns that joint to where it acts again.
/// 2. A fixed direction moving every joint, size 1.
///
/// The fixed direction also stands in when `J` has rank ≤ 1.
fn escape<T: Real>(j: &Matrix3<T>, k: u32) -> (Vector3<T>, T) {
    let third = T::one() / sqrt(c::<T>(3.0));
    let fixed = Vector3::new(third, -third, third);
    let (r0, r1, r2) = (
        j.row(0).transpose(),
        j.row(1).transpose(),
        j.row(2).transpose(),
    );
    let mut best = r0.cross(&r1);
    for v in [r1.cross(&r2), r2.cross(&r0)] {
        if v.norm_squared() > best.norm_squared() {
            best = v;
        }
    }
    let b = sqrt(best.norm_squared());
    let null = if b.finite() && b > sqrt(T::EPSILON) * j.norm_squared() {
        best / b
    } else {
        fixed
    };
    match k {
        0 => (null, c(0.25)),
        1 => (null, c(4.0)),
        _ => (fixed, T::one()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn planar<T: Real>() {
        let (a, b) = (c::<T>(0.4), c::<T>(0.3));
        let tol = c::<T>(1e-5);
        // Two branches, both reach the point.
        let sols = planar2(c::<T>(0.5), c(0.2), a, b).unwrap();
        assert_eq!(sols.len(), 2);
        for (t1, t2) in sols {
            let x = a * t1.cos() + b * (t1 + t2).cos();
            let y = a * t1.sin() + b * (t1 + t2).sin();
            assert!((x - c(0.5)).abs() < tol && (y - c(0.2)).abs() < tol);
        }
        // Stretched: one branch; beyond: none.
        assert_eq!(planar2(c::<T>(0.7), c(0.0), a, b).unwrap().len(), 1);
        assert!(planar2(c::<T>(0.8), c(0.0), a, b).is_none());
        assert!(planar2(c::<T>(f64::NAN), c(0.0), a, b).is_none());
        assert!((wrap(c::<T>(4.0)) - c(4.0 - 2.0 * core::f64::consts::PI)).abs() < tol);
        assert_eq!(wrap(c::<T>(-1.0)), c(-1.0));
    }

    #[test]
    fn planar_f32() {
        planar::<f32>();
    }

    #[test]
    fn planar_f64() {
        planar::<f64>();
    }
}
