//! The tick's inputs and their checks: freshness, finiteness, freeze and
//! jumps, for the master and for each follower.

use nalgebra::{Matrix3, Vector3};

use crate::arm::Arm3;
use crate::math::{FiniteCheck, Real, all_finite};

use super::HitlFault;
use super::params::HitlParams;
use super::state::{FollowerMemory, HitlState};

/// One follower's reading for a tick.
///
/// `hitl` below is the loop of the [`Hitl`](super::Hitl) example: three
/// Cartesian gantries at the origin (`p = (q3, q2, q1)`, m), the triangle
/// `x0` under law (6).
///
/// ```
/// # use hitl_formation::arm::CartesianDims;
/// # use hitl_formation::nalgebra::{Isometry3, Vector3};
/// # use hitl_formation::prelude::*;
/// # let gantry = Arm3::try_new(
/// #     Kinematics::Cartesian(CartesianDims { offset: Vector3::zeros() }),
/// #     Isometry3::identity(),
/// #     JointLimits::unbounded(),
/// # )?;
/// # let x0 = [Vector3::zeros(), Vector3::new(0.3, 0.0, 0.0), Vector3::new(0.0, 0.3, 0.0)];
/// # let shape = Formation::from_reference(Graph::triangle()?, &x0)?;
/// # let law = GradientLaw::uniform(shape, 1.0)?.with_leaders(&[0])?;
/// # let imp = Impedance::builder(1e-3, 200.0).stiffness_diagonal(Vector3::repeat(100.0)).build()?;
/// # let hitl = Hitl::<f64, _, 3, 3>::builder(law, gantry, &[gantry, gantry], imp).build()?;
/// # // A gantry's joints for a tool point: p = (q3, q2, q1).
/// # let q = |x: Vector3<f64>| Vector3::new(x.z, x.y, x.x);
/// let fresh = [FollowerReading::fresh(q(x0[1])), FollowerReading::fresh(q(x0[2]))];
/// let input = |followers| HitlInput {
///     q_master: q(x0[0]),
///     qd_master: Vector3::zeros(),
///     master_age: 0,
///     followers,
/// };
/// let mut state = hitl.new_state();
/// hitl.tick(&mut state, &input(&fresh));
///
/// // Follower 1's reading is 20 ticks old: it holds (zero joint rate, its
/// // last used position in the law) and is flagged; the loop goes on.
/// let late = [FollowerReading { age: 20, ..fresh[0] }, fresh[1]];
/// let out = hitl.tick(&mut state, &input(&late));
/// assert_eq!(out.flags.stale, 1 << 1); // bit i: agent i
/// assert_eq!(out.follower_rates[1], Vector3::zeros());
/// assert_eq!(out.flags.fault, None);
/// # Ok::<(), hitl_formation::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowerReading<T: Real> {
    /// Joint positions `q_i` (rad or m).
    pub q: Vector3<T>,
    /// Measured joint rates, when the follower has them; otherwise the
    /// tick estimates the follower's velocity `J q̇` from its last command.
    /// Non-finite rates are replaced by the last command and flagged
    /// ([`HitlFlags::rates_replaced`](super::HitlFlags::rates_replaced)).
    /// Law (6), and law (9) with a filtered `ė`
    /// ([`RateSource::Filtered`](crate::formation::RateSource)), never read
    /// the followers' velocities.
    pub qd: Option<Vector3<T>>,
    /// Ticks since the reading was taken (0 = this tick).
    pub age: u32,
}

impl<T: Real> FollowerReading<T> {
    /// A fresh reading of joint positions only.
    pub fn fresh(q: Vector3<T>) -> Self {
        Self {
            q,
            qd: None,
            age: 0,
        }
    }
}

/// The joint vectors as `[q1, q2, q3]`: nalgebra's vectors have no
/// `defmt::Format` of their own.
#[cfg(feature = "defmt")]
impl<T: Real + defmt::Format> defmt::Format for FollowerReading<T> {
    fn format(&self, f: defmt::Formatter<'_>) {
        let qd = self.qd.map(|v| [v.x, v.y, v.z]);
        defmt::write!(
            f,
            "FollowerReading {{ q: {}, qd: {}, age: {} }}",
            [self.q.x, self.q.y, self.q.z],
            qd,
            self.age
        );
    }
}

/// The inputs of one tick.
///
/// `hitl` below is the loop of the [`Hitl`](super::Hitl) example: three
/// Cartesian gantries at the origin (`p = (q3, q2, q1)`, m), the triangle
/// `x0` under law (6).
///
/// ```
/// # use hitl_formation::arm::CartesianDims;
/// # use hitl_formation::nalgebra::{Isometry3, Vector3};
/// # use hitl_formation::prelude::*;
/// # let gantry = Arm3::try_new(
/// #     Kinematics::Cartesian(CartesianDims { offset: Vector3::zeros() }),
/// #     Isometry3::identity(),
/// #     JointLimits::unbounded(),
/// # )?;
/// # let x0 = [Vector3::zeros(), Vector3::new(0.3, 0.0, 0.0), Vector3::new(0.0, 0.3, 0.0)];
/// # let shape = Formation::from_reference(Graph::triangle()?, &x0)?;
/// # let law = GradientLaw::uniform(shape, 1.0)?.with_leaders(&[0])?;
/// # let imp = Impedance::builder(1e-3, 200.0).stiffness_diagonal(Vector3::repeat(100.0)).build()?;
/// # let hitl = Hitl::<f64, _, 3, 3>::builder(law, gantry, &[gantry, gantry], imp).build()?;
/// # // A gantry's joints for a tool point: p = (q3, q2, q1).
/// # let q = |x: Vector3<f64>| Vector3::new(x.z, x.y, x.x);
/// use hitl_formation::hitl::HitlFault;
///
/// let readings = [FollowerReading::fresh(q(x0[1])), FollowerReading::fresh(q(x0[2]))];
/// let input = HitlInput {
///     q_master: q(x0[0]),          // joint positions (m: a gantry's joints slide)
///     qd_master: Vector3::zeros(), // joint rates (m/s)
///     master_age: 0,               // read this tick
///     followers: &readings,        // agent i at index i − 1
/// };
/// let mut state = hitl.new_state();
/// assert!(hitl.tick(&mut state, &input).flags.is_nominal()); // on the shape, at rest
///
/// // A master reading older than `max_age` (10 ticks by default) is a fault:
/// // the safe output, no torque and every follower holding.
/// let old = HitlInput { master_age: 11, ..input };
/// let out = hitl.tick(&mut state, &old);
/// assert_eq!(out.flags.fault, Some(HitlFault::MasterStale));
/// assert_eq!(out.torque, Vector3::zeros());
/// # Ok::<(), hitl_formation::Error>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct HitlInput<'a, T: Real> {
    /// Master joint positions `q_m` (rad or m).
    pub q_master: Vector3<T>,
    /// Master joint rates `q̇_m` (rad/s or m/s).
    pub qd_master: Vector3<T>,
    /// Ticks since the master reading was taken.
    pub master_age: u32,
    /// One reading per follower, agent `i` at index `i − 1`.
    pub followers: &'a [FollowerReading<T>],
}

/// The hand as a checked master reading gives it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Hand<T: Real> {
    /// Position `x_h = FK(q_m)` (m).
    pub x: Vector3<T>,
    /// Velocity `ẋ_h = J_m q̇_m` (m/s).
    pub xd: Vector3<T>,
}

/// What became of one follower's reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Reading {
    /// Fresh, finite and plausible: the law sees it.
    Used,
    /// Stale or non-finite: the follower holds at its last used position.
    Held,
    /// Fresh and finite, but its end-effector moved more than
    /// `max_follower_step` since the previous fresh reading: the follower
    /// holds at its last used position.
    Jumped,
}

impl<T: Real, S, const N: usize> HitlState<T, S, N> {
    /// Reads the master: its joint readings finite and fresh, the hand's
    /// position `x_h` (into `x_h`) and Jacobian `J_m` (into the work space)
    /// finite, the joints not frozen, the hand not jumping. Faults, in this
    /// order: [`HitlFault::NonFiniteMaster`], [`HitlFault::MasterStale`],
    /// [`HitlFault::Kinematics`], [`HitlFault::MasterFrozen`],
    /// [`HitlFault::MasterJump`] (only once synced: after a fault the hand's
    /// previous position is not trusted).
    pub(super) fn read_master(
        &mut self,
        arm: &Arm3<T>,
        p: &HitlParams<T>,
        input: &HitlInput<'_, T>,
        x_h: &mut Vector3<T>,
    ) -> Result<Hand<T>, HitlFault> {
        let (q, qd) = (&input.q_master, &input.qd_master);
        let j = &mut self.work.jac[0];
        arm.fk_jacobian_into(q, x_h, j);
        let xd_h = *j * *qd;
        let stale = input.master_age > p.max_age;
        let mut check = FiniteCheck::new();
        check.add_all(q);
        check.add_all(qd);
        check.add_all(x_h);
        check.add_all(j);
        check.add_all(&xd_h);
        if !check.all_finite()
            && let Some(fault) = master_culprit(q, qd, stale, x_h, j, &xd_h)
        {
            return Err(fault);
        }
        if stale {
            return Err(HitlFault::MasterStale);
        }
        let moving = *qd != Vector3::zeros();
        self.frozen_for = if *q == self.last_q_m && moving {
            self.frozen_for.saturating_add(1)
        } else {
            0
        };
        self.last_q_m = *q;
        if p.freeze_ticks > 0 && self.frozen_for >= p.freeze_ticks {
            return Err(HitlFault::MasterFrozen);
        }
        // Both positions are finite and the bound's square is, so a step
        // whose square overflows is a jump too.
        let step2 = (*x_h - self.last_x_h).norm_squared();
        self.last_x_h = *x_h;
        if self.synced && step2 > p.max_master_step2 {
            return Err(HitlFault::MasterJump);
        }
        Ok(Hand { x: *x_h, xd: xd_h })
    }
}

/// Which master check fails, in the documented order (non-finite reading,
/// stale, non-finite kinematics), once the sum of them all was not finite;
/// `None` when all pass (finite values whose sum overflowed).
#[cold]
fn master_culprit<T: Real>(
    q: &Vector3<T>,
    qd: &Vector3<T>,
    stale: bool,
    x_h: &Vector3<T>,
    j: &Matrix3<T>,
    xd_h: &Vector3<T>,
) -> Option<HitlFault> {
    if !(all_finite(q.as_slice()) && all_finite(qd.as_slice())) {
        Some(HitlFault::NonFiniteMaster)
    } else if stale {
        Some(HitlFault::MasterStale)
    } else if !(all_finite(x_h.as_slice()) && all_finite(j.as_slice()) && all_finite(xd_h.as_slice())) {
        Some(HitlFault::Kinematics)
    } else {
        None
    }
}

/// Reads follower `agent` into its position `x` and world Jacobian `j`:
/// a fresh, finite reading is used unless its end-effector moved more than
/// `max_follower_step` from the previous fresh reading's (there is none
/// before the first); otherwise the follower holds at its last used joint
/// positions, whose kinematics `x` and `j` then are. Faults:
/// [`HitlFault::NoFollowerPosition`] when there is nothing to hold at yet,
/// [`HitlFault::Kinematics`] when the kinematics overflow.
pub(super) fn read_follower<T: Real>(
    arm: &Arm3<T>,
    r: &FollowerReading<T>,
    m: &mut FollowerMemory<T>,
    p: &HitlParams<T>,
    agent: usize,
    (x, j): (&mut Vector3<T>, &mut Matrix3<T>),
) -> Result<Reading, HitlFault> {
    let mut reading = FiniteCheck::new();
    reading.add_all(&r.q);
    let fresh = r.age <= p.max_age && (reading.all_finite() || all_finite(r.q.as_slice()));
    if !fresh && !m.have_q {
        return Err(HitlFault::NoFollowerPosition(agent));
    }
    arm.fk_jacobian_into(if fresh { &r.q } else { &m.last_q }, x, j);
    let mut kinematics = FiniteCheck::new();
    kinematics.add_all(x);
    kinematics.add_all(j);
    if !(kinematics.all_finite() || (all_finite(x.as_slice()) && all_finite(j.as_slice()))) {
        return Err(HitlFault::Kinematics);
    }
    if !fresh {
        return Ok(Reading::Held);
    }
    // Both positions are finite, so `step2` is not NaN; a step whose square
    // overflows (+∞) is a jump too.
    let step2 = (*x - m.prev_x).norm_squared();
    m.prev_x = *x;
    if m.have_q && step2 > p.max_follower_step2 {
        // The last used position: its kinematics were finite when it was
        // used, and are the same now.
        arm.fk_jacobian_into(&m.last_q, x, j);
        return Ok(Reading::Jumped);
    }
    m.last_q = r.q;
    m.have_q = true;
    Ok(Reading::Used)
}

/// The joint rates behind a follower's velocity estimate `J q̇`: the
/// measured ones when the reading was used and they are finite, else the
/// last command (`replaced` says when measured rates were refused); zero
/// for a follower that holds.
pub(super) fn follower_joint_rates<T: Real>(
    r: &FollowerReading<T>,
    m: &FollowerMemory<T>,
    reading: Reading,
    replaced: &mut bool,
) -> Vector3<T> {
    match (reading, r.qd) {
        (Reading::Used, Some(qd)) => {
            let mut check = FiniteCheck::new();
            check.add_all(&qd);
            if check.all_finite() || all_finite(qd.as_slice()) {
                qd
            } else {
                *replaced = true;
                m.last_cmd
            }
        }
        (Reading::Used, None) => m.last_cmd,
        (Reading::Held | Reading::Jumped, _) => Vector3::zeros(),
    }
}
