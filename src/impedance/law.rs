//! The update of law (13) and the torque mapping `τ = Jᵀ F (+ g)`.

use nalgebra::{Matrix3, Vector3};

use super::config::Gains;
use super::{Fault, Impedance, TorqueLimitMode};
use crate::Real;
use crate::math::{FiniteCheck, Scaled, all_finite, norm};

/// Mutable per-device state of the impedance law: the derivative filters
/// and the last torque (for the rate limit).
///
/// The state holds signals in physical units (`ė` in m/s, `ë` in m/s²,
/// `τ` in N·m), never gains, so any valid [`Impedance`] can drive it at
/// any time (bumpless gain change).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpedanceState<T: Real> {
    e_prev: Vector3<T>,
    vel: Vector3<T>,
    acc: Vector3<T>,
    tau_prev: Vector3<T>,
    primed: bool,
    fault: Option<Fault>,
}

impl<T: Real> Default for ImpedanceState<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real> ImpedanceState<T> {
    /// A fresh state: unprimed filters, last torque zero, no fault.
    pub fn new() -> Self {
        Self {
            e_prev: Vector3::zeros(),
            vel: Vector3::zeros(),
            acc: Vector3::zeros(),
            tau_prev: Vector3::zeros(),
            primed: false,
            fault: None,
        }
    }

    /// Clears a latched fault and restarts the filters: the next update
    /// takes its error as the previous one (no derivative kick), and the
    /// torque-rate limit starts from zero torque.
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// The filtered error rate `ė` of the last update (m/s).
    pub fn velocity(&self) -> Vector3<T> {
        self.vel
    }
    /// The filtered error acceleration `ë` of the last update (m/s²).
    pub fn acceleration(&self) -> Vector3<T> {
        self.acc
    }
    /// The last torque returned by [`Impedance::step`] (N·m).
    pub fn last_torque(&self) -> Vector3<T> {
        self.tau_prev
    }
    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Stores a checked update's filter memory; primes the filters.
    #[inline(always)]
    fn commit(&mut self, e: &Vector3<T>, v: &Vector3<T>, a: &Vector3<T>) {
        self.e_prev = *e;
        self.vel = *v;
        self.acc = *a;
        self.primed = true;
    }

    fn latch(&mut self, f: Fault) -> Fault {
        *self = Self::new();
        self.fault = Some(f);
        f
    }
}

/// What limited or stopped an update. All `false`/`None` is nominal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub struct Status {
    /// The Cartesian force was scaled down to the force limit.
    pub force_saturated: bool,
    /// Joint `i`'s torque limit was active: with
    /// [`TorqueLimitMode::ScaleUniform`] the joint that set the scale
    /// factor, with [`TorqueLimitMode::ClampPerJoint`] every clamped joint.
    pub torque_limited: [bool; 3],
    /// The gravity-compensation torque alone exceeded a joint limit and was
    /// clamped (no haptic torque was applied).
    pub gravity_clamped: bool,
    /// The torque change was scaled down to the torque-rate limit.
    pub rate_limited: bool,
    /// The update faulted: force and torque are zero.
    pub fault: Option<Fault>,
}

impl Status {
    /// `true` when no limit was active and no fault occurred.
    pub fn is_nominal(&self) -> bool {
        *self == Self::default()
    }
    fn faulted(f: Fault) -> Self {
        Self {
            fault: Some(f),
            ..Self::default()
        }
    }
}

/// Result of [`Impedance::update`]: the Cartesian force only.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct ForceOutput<T: Real> {
    /// The force `F` (N) to render, after saturation; pulls the hand toward
    /// the master reference (along `e = x_m − x_h` for positive `K`).
    pub force: Vector3<T>,
    /// Limits and faults.
    pub status: Status,
}

impl<T: Real> ForceOutput<T> {
    fn faulted(f: Fault) -> Self {
        Self {
            force: Vector3::zeros(),
            status: Status::faulted(f),
        }
    }
}

/// Result of [`Impedance::step`]: force and joint torques.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct ImpedanceOutput<T: Real> {
    /// The saturated Cartesian force `F` (N) fed to the torque mapping.
    pub force: Vector3<T>,
    /// The joint torques `τ` (N·m) to command, after all limits.
    pub torque: Vector3<T>,
    /// Limits and faults.
    pub status: Status,
}

impl<T: Real> ImpedanceOutput<T> {
    fn faulted(f: Fault) -> Self {
        Self {
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
            status: Status::faulted(f),
        }
    }
}

impl<T: Real> Impedance<T> {
    /// One sample of law (13): the force for error `e = x_m − x_h` (m).
    ///
    /// Implements, with `(β, γ)` from
    /// [`filter_coefficients`](Self::filter_coefficients):
    ///
    /// ```text
    /// v_k = β v_{k−1} + γ (e_k − e_{k−1})        ė estimate (m/s)
    /// a_k = β a_{k−1} + γ (v_k − v_{k−1})        ë estimate (m/s²)
    /// F_k = K e_k + D v_k + M a_k                (13), N
    /// ```
    ///
    /// then scales `F_k` to `|F_k| ≤ f_max` if a force limit is set. The
    /// first update after [`ImpedanceState::new`] or
    /// [`ImpedanceState::reset`] uses `e_{−1} = e_0`, `v = a = 0`. Diagonal
    /// gains are applied per axis (the zero products are skipped), so a
    /// zero component of `F` may be `−0` where the full products give `+0`.
    ///
    /// Never panics, never allocates. A non-finite `e` or state, or an
    /// overflowing force, returns zero force with
    /// [`Status::fault`] set and latches the fault in `state` until
    /// [`ImpedanceState::reset`].
    pub fn update(&self, state: &mut ImpedanceState<T>, e: &Vector3<T>) -> ForceOutput<T> {
        if let Some(f) = state.fault {
            return ForceOutput::faulted(f);
        }
        let (v, a, f) = self.filter_force(state, e);
        // One test of everything read and computed (NaN and ±∞ survive a
        // sum); `a` stands for `e`, `v` and the filter state (see
        // `filter_force`). The cold path names the culprit, or clears an
        // overflowing sum of finite values.
        let mut check = FiniteCheck::new();
        check.add_all(&a);
        check.add_all(&f);
        check.add_all(&state.tau_prev);
        if !check.all_finite()
            && let Some(fault) = force_fault(state, e, &v, &a, &f)
        {
            return ForceOutput::faulted(state.latch(fault));
        }
        state.commit(e, &v, &a);
        let mut status = Status::default();
        let force = self.saturate(f, &mut status.force_saturated);
        ForceOutput { force, status }
    }

    /// One sample of law (13) mapped to joint torques:
    /// `τ = J(q)ᵀ F + g`, then torque limits and the torque-rate limit.
    ///
    /// `jacobian` is the master's position Jacobian `J = ∂x/∂q` (m/rad or
    /// m/m per column), `gravity` the optional gravity-compensation torque
    /// `g` (N·m) to add. `F` is [`update`](Self::update)'s force; `Jᵀ F` is
    /// the joint torque whose power equals the Cartesian power,
    /// `τᵀ q̇ = Fᵀ (J q̇)`. Limits, in order:
    ///
    /// 1. torque limits as [`TorqueLimitMode`] says;
    /// 2. rate limit: `Δ = τ − τ_{k−1}` is scaled by
    ///    `s = min(1, min_i ρ_i T / |Δ_i|)`. As a convex combination of two
    ///    torques within the limits, the result stays within them.
    ///
    /// Never panics, never allocates. Any non-finite input or state, or an
    /// overflow, returns zero force and zero torque (not rate limited) with
    /// [`Status::fault`] set, latched until [`ImpedanceState::reset`]. The
    /// fault names the first culprit in the order Jacobian, gravity, error,
    /// state, force, torque.
    pub fn step(
        &self,
        state: &mut ImpedanceState<T>,
        e: &Vector3<T>,
        jacobian: &Matrix3<T>,
        gravity: Option<&Vector3<T>>,
    ) -> ImpedanceOutput<T> {
        if let Some(f) = state.fault {
            return ImpedanceOutput::faulted(f);
        }
        let (v, a, f) = self.filter_force(state, e);
        let mut status = Status::default();
        let force = self.saturate(f, &mut status.force_saturated);
        let haptic = jacobian.tr_mul(&force);
        // One test of everything read and computed, after the fact (nothing
        // is committed before it), as a sum: NaN and ±∞ survive a sum and
        // every step here (`0·∞` is NaN), so a sum stands for what it was
        // computed from. `a` stands for `e`, `v` and the filter state (see
        // `filter_force`); `τ` for `Jᵀ F` (every Jacobian entry multiplies
        // a component of `F`) and `g`; the saturated `F` for the force of
        // (13) (the saturation returns it as it is unless its norm exceeds
        // the limit, which a NaN norm does not, and then divides an infinite
        // component by the infinite `max|F_i|`: NaN). A torque limit would
        // clamp an infinite value to a finite one, so with limits `Jᵀ F` and
        // `g` are summed in themselves.
        // The cold path names the first culprit in the documented order, or
        // clears an overflowing sum of finite values.
        let mut check = FiniteCheck::new();
        let tau = if self.torque_limits.is_none() && self.torque_step.is_none() {
            let tau = match gravity {
                None => haptic,
                Some(g) => haptic + g,
            };
            check.add_all(&tau);
            tau
        } else {
            let tau = self.limit_torque(haptic, gravity, state.tau_prev, &mut status);
            check.add_all(&haptic);
            check.add_all(&tau);
            if let Some(g) = gravity {
                check.add_all(g);
            }
            tau
        };
        check.add_all(&a);
        check.add_all(&state.tau_prev);
        if !check.all_finite()
            && let Some(fault) = self.step_fault(state, e, jacobian, gravity, tau)
        {
            return ImpedanceOutput::faulted(state.latch(fault));
        }
        state.commit(e, &v, &a);
        state.tau_prev = tau;
        ImpedanceOutput {
            force,
            torque: tau,
            status,
        }
    }

    /// `τ = Jᵀ F + g` through the torque limits and the torque-rate limit,
    /// as [`step`](Self::step) documents, setting the limits' status flags.
    #[inline(always)]
    fn limit_torque(
        &self,
        haptic: Vector3<T>,
        gravity: Option<&Vector3<T>>,
        tau_prev: Vector3<T>,
        status: &mut Status,
    ) -> Vector3<T> {
        let g = gravity.copied().unwrap_or_else(Vector3::zeros);
        let mut tau = match self.torque_limits {
            None => haptic + g,
            Some(lim) => match self.torque_limit_mode {
                TorqueLimitMode::ScaleUniform => scale_uniform(
                    haptic,
                    g,
                    lim,
                    &mut status.torque_limited,
                    &mut status.gravity_clamped,
                ),
                TorqueLimitMode::ClampPerJoint => {
                    clamp(haptic + g, lim, &mut status.torque_limited)
                }
            },
        };
        if let Some(step) = self.torque_step {
            let d = tau - tau_prev;
            let (da, m): ([T; 3], [T; 3]) = (d.into(), step.into());
            let mut s = T::one();
            for i in 0..3 {
                let ad = da[i].abs();
                if ad * s > m[i] {
                    s = m[i] / ad;
                }
            }
            if s < T::one() {
                status.rate_limited = true;
                tau = tau_prev + d * s;
                if let Some(lim) = self.torque_limits {
                    // Rounding guard: the convex combination is in range
                    // up to an ulp.
                    tau = clamp(tau, lim, &mut [false; 3]);
                }
            }
        }
        tau
    }

    /// Which input, state or result of [`step`](Self::step) is not finite,
    /// in the order Jacobian, gravity, error, state, force (`v`, `a`, `F`),
    /// torque (`Jᵀ F`, `τ`); `None` when all are (a sum that overflowed).
    /// The state is as `step` found it, so the force stage is recomputed
    /// (the same operations on the same values: the same results) rather
    /// than kept in memory on the hot path.
    #[cold]
    #[inline(never)]
    fn step_fault(
        &self,
        state: &ImpedanceState<T>,
        e: &Vector3<T>,
        jacobian: &Matrix3<T>,
        gravity: Option<&Vector3<T>>,
        tau: Vector3<T>,
    ) -> Option<Fault> {
        if !all_finite(jacobian.as_slice()) {
            return Some(Fault::NonFiniteInput("jacobian"));
        }
        if !gravity.is_none_or(|g| all_finite(g.as_slice())) {
            return Some(Fault::NonFiniteInput("gravity"));
        }
        let (v, a, f) = self.filter_force(state, e);
        if let Some(fault) = force_fault(state, e, &v, &a, &f) {
            return Some(fault);
        }
        let haptic = jacobian.tr_mul(&self.saturate(f, &mut false));
        if !(all_finite(haptic.as_slice()) && all_finite(tau.as_slice())) {
            return Some(Fault::NonFiniteOutput("torque"));
        }
        None
    }

    /// The filters and force (13) of one sample, `(v, a, F)` before
    /// saturation, without checks and without touching the state.
    ///
    /// Every component of `a` is computed from the same component of `v`,
    /// `e` and the filter state, and every operation propagates NaN and ±∞
    /// (`β = 0` makes `0·∞ = NaN`), so `a` is finite only if those are:
    /// a primed state's memory is used, an unprimed state's is zero (as
    /// [`ImpedanceState::new`] made it; only [`ImpedanceState::commit`]
    /// primes it, with checked values).
    #[inline(always)]
    fn filter_force(
        &self,
        state: &ImpedanceState<T>,
        e: &Vector3<T>,
    ) -> (Vector3<T>, Vector3<T>, Vector3<T>) {
        let (e_prev, v_prev, a_prev) = if state.primed {
            (state.e_prev, state.vel, state.acc)
        } else {
            (*e, Vector3::zeros(), Vector3::zeros())
        };
        let v = v_prev * self.beta + (e - e_prev) * self.gamma;
        let a = a_prev * self.beta + (v - v_prev) * self.gamma;
        let f = match &self.gains {
            Gains::DiagonalNoMass { k, d } => k.component_mul(e) + d.component_mul(&v),
            Gains::Diagonal { k, d, m } => {
                k.component_mul(e) + d.component_mul(&v) + m.component_mul(&a)
            }
            Gains::Full => self.stiffness * e + self.damping * v + self.mass * a,
        };
        (v, a, f)
    }

    /// Scales `f` to `|f| ≤ f_max` if a force limit is set.
    #[inline(always)]
    fn saturate(&self, f: Vector3<T>, saturated: &mut bool) -> Vector3<T> {
        let Some(f_max) = self.force_limit else {
            return f;
        };
        // The squared norm rules out the limit cheaply (no square root) when
        // it is clearly below it with both squares normal and finite (the
        // bound is precomputed); otherwise the overflow-safe norm decides.
        if f.norm_squared() <= self.force_clear_sq {
            return f;
        }
        let n = norm(&f);
        if n > f_max {
            // Unit direction first (through f / max|f_i|, which cannot
            // overflow): f_max / n would underflow for a huge force and a
            // small limit, and n itself overflows for |f| > the type's
            // maximum.
            *saturated = true;
            return Scaled::of(&f).with_norm(f_max);
        }
        f
    }
}

/// Which input or result of the force stage is not finite (in the order
/// error, state, force), `None` when all are (a sum that overflowed).
#[cold]
#[inline(never)]
fn force_fault<T: Real>(
    state: &ImpedanceState<T>,
    e: &Vector3<T>,
    v: &Vector3<T>,
    a: &Vector3<T>,
    f: &Vector3<T>,
) -> Option<Fault> {
    let st = [state.e_prev, state.vel, state.acc, state.tau_prev];
    if !all_finite(e.as_slice()) {
        Some(Fault::NonFiniteInput("error"))
    } else if !st.iter().all(|x| all_finite(x.as_slice())) {
        Some(Fault::NonFiniteState)
    } else if ![v, a, f].iter().all(|x| all_finite(x.as_slice())) {
        Some(Fault::NonFiniteOutput("force"))
    } else {
        None
    }
}

/// `|x_i| ≤ lim_i`, recording clamped joints.
fn clamp<T: Real>(x: Vector3<T>, lim: Vector3<T>, hit: &mut [bool; 3]) -> Vector3<T> {
    let (x, l): ([T; 3], [T; 3]) = (x.into(), lim.into());
    let mut out = x;
    for i in 0..3 {
        if x[i] > l[i] {
            out[i] = l[i];
            hit[i] = true;
        } else if x[i] < -l[i] {
            out[i] = -l[i];
            hit[i] = true;
        }
    }
    out.into()
}

/// `g + s·haptic` with the largest `s ∈ [0, 1]` keeping every joint within
/// its limit; see [`TorqueLimitMode::ScaleUniform`].
#[inline]
fn scale_uniform<T: Real>(
    haptic: Vector3<T>,
    g: Vector3<T>,
    lim: Vector3<T>,
    torque_limited: &mut [bool; 3],
    gravity_clamped: &mut bool,
) -> Vector3<T> {
    let mut gravity_hit = [false; 3];
    let gc = clamp(g, lim, &mut gravity_hit);
    if gravity_hit.iter().any(|&h| h) {
        *gravity_clamped = true;
        *torque_limited = gravity_hit;
        return gc;
    }
    let (h, gv, l): ([T; 3], [T; 3], [T; 3]) = (haptic.into(), g.into(), lim.into());
    let mut s = T::one();
    let mut binding = None;
    for i in 0..3 {
        // Room left on this joint in the direction of h.
        let room = if h[i] > T::zero() {
            l[i] - gv[i]
        } else if h[i] < T::zero() {
            -l[i] - gv[i]
        } else {
            continue;
        };
        // room/h ≥ 0: g is within the limits here.
        let s_i = room / h[i];
        if s_i < s {
            s = s_i;
            binding = Some(i);
        }
    }
    if let Some(flag) = binding.and_then(|i| torque_limited.get_mut(i)) {
        *flag = true;
    }
    // Rounding guard: g + s·h is within the limits up to an ulp.
    clamp(g + haptic * s, lim, &mut [false; 3])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corrupted_state_faults<T: Real>() {
        let cfg = Impedance::<T>::builder(T::of_f64(1e-3), T::of_f64(100.0))
            .stiffness_diagonal(Vector3::repeat(T::of_f64(10.0)))
            .build()
            .expect("valid");
        let e = Vector3::repeat(T::of_f64(0.01));
        let mut st = ImpedanceState::new();
        cfg.update(&mut st, &e);
        st.vel.y = T::of_f64(f64::NAN);
        let out = cfg.step(&mut st, &e, &Matrix3::identity(), None);
        assert_eq!(out.status.fault, Some(Fault::NonFiniteState));
        assert_eq!(
            (out.force, out.torque),
            (Vector3::zeros(), Vector3::zeros())
        );
        assert_eq!(st.fault(), Some(Fault::NonFiniteState));
        st.reset();
        assert!(cfg.update(&mut st, &e).status.is_nominal());
        st.tau_prev.x = T::of_f64(f64::INFINITY);
        let out = cfg.update(&mut st, &e);
        assert_eq!(out.status.fault, Some(Fault::NonFiniteState));
    }

    fn fault_order<T: Real>() {
        let f = T::of_f64;
        let nan = f(f64::NAN);
        let inf = f(f64::INFINITY);
        let base = Impedance::<T>::builder(f(1e-3), f(200.0))
            .stiffness_diagonal(Vector3::repeat(f(100.0)))
            .damping_diagonal(Vector3::repeat(f(1.0)));
        let lim = Vector3::repeat(f(1.0));
        let cfgs = [
            base.build().expect("valid"),
            base.torque_limits(lim).build().expect("valid"),
            base.torque_limits(lim)
                .torque_limit_mode(TorqueLimitMode::ClampPerJoint)
                .build()
                .expect("valid"),
            base.torque_rate_limit(Vector3::repeat(f(10.0)))
                .build()
                .expect("valid"),
            base.stiffness(Matrix3::new(
                f(100.0),
                f(1.0),
                f(0.0),
                f(1.0),
                f(100.0),
                f(0.0),
                f(0.0),
                f(0.0),
                f(100.0),
            ))
            .mass_diagonal(Vector3::repeat(f(0.01)))
            .build()
            .expect("valid"),
        ];
        let good = Vector3::new(f(0.01), f(0.0), f(-0.02));
        let j = Matrix3::identity();
        let mut jn = j;
        jn[(1, 2)] = nan;
        let g_inf = Vector3::new(f(0.0), inf, f(0.0));
        let big = if f(1e300).finite() { 1e300 } else { 1e37 };
        let e_nan = Vector3::new(nan, f(0.0), f(0.0));
        for cfg in &cfgs {
            let run = |e: &Vector3<T>, j: &Matrix3<T>, g: Option<&Vector3<T>>| {
                let mut st = ImpedanceState::new();
                // Primed, then the update under test.
                assert!(
                    cfg.step(&mut st, &good, &Matrix3::identity(), None)
                        .status
                        .fault
                        .is_none()
                );
                let out = cfg.step(&mut st, e, j, g);
                assert_eq!(
                    (out.force, out.torque),
                    (Vector3::zeros(), Vector3::zeros())
                );
                assert_eq!(st.fault(), out.status.fault);
                out.status.fault
            };
            let input = |s| Some(Fault::NonFiniteInput(s));
            assert_eq!(run(&e_nan, &jn, Some(&g_inf)), input("jacobian"));
            assert_eq!(run(&e_nan, &j, Some(&g_inf)), input("gravity"));
            assert_eq!(run(&e_nan, &j, None), input("error"));
            assert_eq!(run(&Vector3::repeat(inf), &j, None), input("error"));
            // An overflowing force, and a finite force whose Jᵀ F overflows
            // (clamped to the limits, it would be finite).
            assert_eq!(
                run(&Vector3::repeat(T::max_value().unwrap_or(inf)), &j, None),
                Some(Fault::NonFiniteOutput("force"))
            );
            assert_eq!(
                run(&good, &(j * T::max_value().unwrap_or(inf)), None),
                Some(Fault::NonFiniteOutput("torque"))
            );
            // A corrupted last torque.
            let mut st = ImpedanceState::new();
            cfg.step(&mut st, &good, &j, None);
            st.tau_prev.z = nan;
            let out = cfg.step(&mut st, &good, &j, None);
            assert_eq!(out.status.fault, Some(Fault::NonFiniteState));
            // A finite sum that overflows is no fault.
            let mut st = ImpedanceState::new();
            let g = Vector3::new(f(big), f(big), f(0.0));
            if cfg.torque_limits().is_none() && cfg.torque_rate_limit().is_none() {
                let out = cfg.step(&mut st, &good, &j, Some(&g));
                assert_eq!(out.status.fault, None);
            }
        }
    }

    #[test]
    fn fault_order_f32() {
        fault_order::<f32>();
    }

    #[test]
    fn fault_order_f64() {
        fault_order::<f64>();
    }

    /// The diagonal gains give the full mat-vecs' force (`==`: up to the
    /// sign of a zero) and the same state; `update` and `step` agree.
    fn diagonal_is_full<T: Real>() {
        let f = T::of_f64;
        for m in [0.0, 0.05] {
            let cfg = Impedance::<T>::builder(f(1e-3), f(300.0))
                .stiffness_diagonal(Vector3::new(f(300.0), f(0.0), f(120.0)))
                .damping_diagonal(Vector3::new(f(3.0), f(2.0), f(0.0)))
                .mass_diagonal(Vector3::new(f(m), f(0.0), f(m)))
                .force_limit(f(5.0))
                .build()
                .expect("valid");
            assert!(!matches!(cfg.gains, Gains::Full));
            let (mut s1, mut s2) = (ImpedanceState::new(), ImpedanceState::new());
            let j = Matrix3::new(
                f(0.1),
                f(-0.2),
                f(0.0),
                f(0.3),
                f(0.1),
                f(0.05),
                f(0.0),
                f(0.2),
                f(-0.1),
            );
            for k in 0..200 {
                let x = f(k as f64 * 0.05);
                let e = Vector3::new(x.sin() * f(0.02), -x.cos() * f(0.01), f(0.03) * x.sin());
                let prev = s1;
                let out = cfg.step(&mut s1, &e, &j, None);
                let u = cfg.update(&mut s2, &e);
                assert_eq!(
                    (u.force, u.status.force_saturated),
                    (out.force, out.status.force_saturated)
                );
                assert_eq!(s1.velocity(), s2.velocity());
                let full = cfg.stiffness * e + cfg.damping * s1.vel + cfg.mass * s1.acc;
                let mut sat = false;
                assert_eq!(cfg.saturate(full, &mut sat), out.force);
                assert_eq!(out.torque, j.tr_mul(&out.force));
                assert!(prev.primed || k == 0);
            }
        }
    }

    #[test]
    fn diagonal_is_full_f32() {
        diagonal_is_full::<f32>();
    }

    #[test]
    fn diagonal_is_full_f64() {
        diagonal_is_full::<f64>();
    }

    #[test]
    fn corrupted_state_faults_f32() {
        corrupted_state_faults::<f32>();
    }

    #[test]
    fn corrupted_state_faults_f64() {
        corrupted_state_faults::<f64>();
    }
}
