//! The update of law (13) and the torque mapping `τ = Jᵀ F (+ g)`.

use nalgebra::{Matrix3, Vector3};

use super::{Fault, Impedance, TorqueLimitMode};
use crate::Real;
use crate::scalar::all_finite;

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

    fn latch(&mut self, f: Fault) -> Fault {
        *self = Self::new();
        self.fault = Some(f);
        f
    }
}

/// What limited or stopped an update. All `false`/`None` is nominal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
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

/// Euclidean norm without overflow or underflow for finite input.
#[inline]
fn norm3<T: Real>(v: &Vector3<T>) -> T {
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
    /// [`ImpedanceState::reset`] uses `e_{−1} = e_0`, `v = a = 0`.
    ///
    /// Never panics, never allocates. A non-finite `e` or state, or an
    /// overflowing force, returns zero force with
    /// [`Status::fault`] set and latches the fault in `state` until
    /// [`ImpedanceState::reset`].
    pub fn update(&self, state: &mut ImpedanceState<T>, e: &Vector3<T>) -> ForceOutput<T> {
        match self.force(state, e) {
            Ok((force, force_saturated)) => ForceOutput {
                force,
                status: Status {
                    force_saturated,
                    ..Status::default()
                },
            },
            Err(f) => ForceOutput {
                force: Vector3::zeros(),
                status: Status::faulted(f),
            },
        }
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
    /// [`Status::fault`] set, latched until [`ImpedanceState::reset`].
    pub fn step(
        &self,
        state: &mut ImpedanceState<T>,
        e: &Vector3<T>,
        jacobian: &Matrix3<T>,
        gravity: Option<&Vector3<T>>,
    ) -> ImpedanceOutput<T> {
        match self.step_inner(state, e, jacobian, gravity) {
            Ok(out) => out,
            Err(f) => ImpedanceOutput {
                force: Vector3::zeros(),
                torque: Vector3::zeros(),
                status: Status::faulted(f),
            },
        }
    }

    fn step_inner(
        &self,
        state: &mut ImpedanceState<T>,
        e: &Vector3<T>,
        jacobian: &Matrix3<T>,
        gravity: Option<&Vector3<T>>,
    ) -> Result<ImpedanceOutput<T>, Fault> {
        if let Some(f) = state.fault {
            return Err(f);
        }
        let g = gravity.copied().unwrap_or_else(Vector3::zeros);
        // Inputs first, in the documented order (Jacobian, gravity, then
        // the force stage's error and state): one test of a sum.
        if !(jacobian.sum() + g.sum()).finite()
            && let Some(fault) = input_fault(jacobian, &g)
        {
            return Err(state.latch(fault));
        }
        let (force, force_saturated) = self.force(state, e)?;
        let mut status = Status {
            force_saturated,
            ..Status::default()
        };
        let haptic = jacobian.tr_mul(&force);
        let mut tau = match self.torque_limits {
            None => haptic + g,
            Some(lim) => match self.torque_limit_mode {
                TorqueLimitMode::ScaleUniform => scale_uniform(&haptic, &g, &lim, &mut status),
                TorqueLimitMode::ClampPerJoint => {
                    clamp(&(haptic + g), &lim, &mut status.torque_limited)
                }
            },
        };
        if let Some(step) = self.torque_step {
            let d = tau - state.tau_prev;
            let mut s = T::one();
            for (di, mi) in d.iter().zip(step.iter()) {
                let ad = di.abs();
                if ad * s > *mi {
                    s = *mi / ad;
                }
            }
            if s < T::one() {
                status.rate_limited = true;
                tau = state.tau_prev + d * s;
                if let Some(lim) = self.torque_limits {
                    // Rounding guard: the convex combination is in range
                    // up to an ulp.
                    let mut unused = [false; 3];
                    tau = clamp(&tau, &lim, &mut unused);
                }
            }
        }
        // `Jᵀ F` is summed in itself because a torque limit would clamp an
        // overflowed (infinite) value to a finite one.
        if !((haptic.sum() + tau.sum()).finite()
            || (all_finite(haptic.as_slice()) && all_finite(tau.as_slice())))
        {
            return Err(state.latch(Fault::NonFiniteOutput("torque")));
        }
        state.tau_prev = tau;
        Ok(ImpedanceOutput {
            force,
            torque: tau,
            status,
        })
    }

    /// Filters, force (13), saturation. Commits the state only on success.
    fn force(
        &self,
        state: &mut ImpedanceState<T>,
        e: &Vector3<T>,
    ) -> Result<(Vector3<T>, bool), Fault> {
        if let Some(f) = state.fault {
            return Err(f);
        }
        let (e_prev, v_prev, a_prev) = if state.primed {
            (state.e_prev, state.vel, state.acc)
        } else {
            (*e, Vector3::zeros(), Vector3::zeros())
        };
        let v = v_prev * self.beta + (e - e_prev) * self.gamma;
        let a = a_prev * self.beta + (v - v_prev) * self.gamma;
        let mut f = self.stiffness * e + self.damping * v + self.mass * a;
        // One test of everything read and computed (NaN and ±∞ survive a
        // sum; the state is summed in itself, used or not); the cold path
        // names the culprit, or clears an overflowing sum of finite values.
        let st = state.e_prev + state.vel + state.acc + state.tau_prev;
        if !(e.sum() + st.sum() + v.sum() + a.sum() + f.sum()).finite()
            && let Some(fault) = force_fault(state, e, &v, &a, &f)
        {
            return Err(state.latch(fault));
        }
        state.e_prev = *e;
        state.vel = v;
        state.acc = a;
        state.primed = true;
        let mut saturated = false;
        if let Some(f_max) = self.force_limit {
            // The squared norm rules out the limit cheaply (no square root)
            // when it is clearly below it with both squares normal and
            // finite; otherwise the overflow-safe norm decides.
            let n2 = f.norm_squared();
            let lim2 = f_max * f_max;
            let clearly_below =
                n2.finite() && lim2 >= T::MIN_POSITIVE && n2 <= lim2 * T::of_f64(0.99);
            if !clearly_below
                && let n = norm3(&f)
                && n > f_max
            {
                // Unit direction first (through f / max|f_i|, which cannot
                // overflow): f_max / n would underflow for a huge force and a
                // small limit, and n itself overflows for |f| > the type's
                // maximum.
                let m = f.amax();
                let unit = f / m;
                f = unit * (f_max / unit.norm_squared().sqrt_fast());
                saturated = true;
            }
        }
        Ok((f, saturated))
    }
}

/// `|x_i| ≤ lim_i`, recording clamped joints.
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

/// Which input of the torque mapping is not finite (Jacobian, then
/// gravity), `None` when both are (a sum that overflowed).
#[cold]
#[inline(never)]
fn input_fault<T: Real>(jacobian: &Matrix3<T>, g: &Vector3<T>) -> Option<Fault> {
    if !all_finite(jacobian.as_slice()) {
        Some(Fault::NonFiniteInput("jacobian"))
    } else if !all_finite(g.as_slice()) {
        Some(Fault::NonFiniteInput("gravity"))
    } else {
        None
    }
}

fn clamp<T: Real>(x: &Vector3<T>, lim: &Vector3<T>, hit: &mut [bool; 3]) -> Vector3<T> {
    let mut out = *x;
    for ((o, l), h) in out.iter_mut().zip(lim.iter()).zip(hit.iter_mut()) {
        if *o > *l {
            *o = *l;
            *h = true;
        } else if *o < -*l {
            *o = -*l;
            *h = true;
        }
    }
    out
}

/// `g + s·haptic` with the largest `s ∈ [0, 1]` keeping every joint within
/// its limit; see [`TorqueLimitMode::ScaleUniform`].
fn scale_uniform<T: Real>(
    haptic: &Vector3<T>,
    g: &Vector3<T>,
    lim: &Vector3<T>,
    status: &mut Status,
) -> Vector3<T> {
    let mut gravity_hit = [false; 3];
    let gc = clamp(g, lim, &mut gravity_hit);
    if gravity_hit.iter().any(|&h| h) {
        status.gravity_clamped = true;
        status.torque_limited = gravity_hit;
        return gc;
    }
    let mut s = T::one();
    let mut binding = None;
    for (i, ((h, gi), l)) in haptic.iter().zip(g.iter()).zip(lim.iter()).enumerate() {
        // Room left on this joint in the direction of h.
        let room = if *h > T::zero() {
            *l - *gi
        } else if *h < T::zero() {
            -*l - *gi
        } else {
            continue;
        };
        // room/h ≥ 0: g is within the limits here.
        let s_i = room / *h;
        if s_i < s {
            s = s_i;
            binding = Some(i);
        }
    }
    if let Some(flag) = binding.and_then(|i| status.torque_limited.get_mut(i)) {
        *flag = true;
    }
    let mut unused = [false; 3];
    // Rounding guard: g + s·h is within the limits up to an ulp.
    clamp(&(g + haptic * s), lim, &mut unused)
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

    #[test]
    fn corrupted_state_faults_f32() {
        corrupted_state_faults::<f32>();
    }

    #[test]
    fn corrupted_state_faults_f64() {
        corrupted_state_faults::<f64>();
    }
}
