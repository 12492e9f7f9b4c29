//! [`HitlState`]: what the loop remembers between ticks.

use nalgebra::{Matrix3, Vector3};

use crate::formation::FormationLaw;
use crate::impedance::ImpedanceState;
use crate::math::Real;

/// The mutable state of a [`Hitl`](super::Hitl) loop, from
/// [`Hitl::new_state`](super::Hitl::new_state).
#[derive(Clone, Debug)]
pub struct HitlState<T: Real, S, const N: usize> {
    /// The law's state for the followers' commands (leader at `x_h`).
    pub(super) law_followers: S,
    /// The law's state for the leader at the reference `x_m`.
    pub(super) law_reference: S,
    pub(super) impedance: ImpedanceState<T>,
    /// `x_m` follows the hand; `false` until the first good tick and after
    /// every fault.
    pub(super) synced: bool,
    /// The master reference `x_m` (m) and its rate `ẋ_m` (m/s).
    pub(super) x_m: Vector3<T>,
    pub(super) xd_m: Vector3<T>,
    /// The hand's position at the last tick that reached the jump check.
    pub(super) last_x_h: Vector3<T>,
    /// The master's joint positions at the last tick that reached the
    /// freeze check, and for how many ticks they have not changed.
    pub(super) last_q_m: Vector3<T>,
    pub(super) frozen_for: u32,
    /// By agent (entry 0, the master's, unused).
    pub(super) followers: [FollowerMemory<T>; N],
    pub(super) work: Work<T, N>,
}

impl<T: Real, S, const N: usize> HitlState<T, S, N> {
    pub(super) fn new(law_state: impl Fn() -> S) -> Self {
        Self {
            law_followers: law_state(),
            law_reference: law_state(),
            impedance: ImpedanceState::new(),
            synced: false,
            x_m: Vector3::zeros(),
            xd_m: Vector3::zeros(),
            last_x_h: Vector3::zeros(),
            last_q_m: Vector3::zeros(),
            frozen_for: 0,
            followers: [FollowerMemory::empty(); N],
            work: Work {
                jac: [Matrix3::zeros(); N],
                vel: [Vector3::zeros(); N],
                u: [Vector3::zeros(); N],
                pos_m: [Vector3::zeros(); N],
            },
        }
    }

    /// The master reference `x_m` (m).
    pub fn reference(&self) -> Vector3<T> {
        self.x_m
    }

    /// The impedance law's state.
    pub fn impedance(&self) -> &ImpedanceState<T> {
        &self.impedance
    }
}

/// The [`HitlState`] of a loop whose law is `L`: the name to store it
/// under, e.g. `HitlStateOf<f32, ModifiedLaw<f32, 3, 3>, 3>` beside a
/// `Hitl<f32, ModifiedLaw<f32, 3, 3>, 3, 3>`.
pub type HitlStateOf<T, L, const N: usize> = HitlState<T, <L as FormationLaw<T, 3>>::State, N>;

/// What the loop remembers of one follower between ticks.
#[derive(Clone, Copy, Debug)]
pub(super) struct FollowerMemory<T: Real> {
    /// The last joint positions used (rad or m), valid when `have_q`.
    pub last_q: Vector3<T>,
    /// A reading has been used. The first fresh reading always is (it has
    /// nothing to jump from), so this also says that `prev_x` is valid.
    pub have_q: bool,
    /// The end-effector position of the last fresh reading, used or not
    /// (m): the reference of the jump check, valid when `have_q`. It stays
    /// valid through faults and stale spells (the follower holds).
    pub prev_x: Vector3<T>,
    /// The last joint-rate command (rad/s or m/s).
    pub last_cmd: Vector3<T>,
}

impl<T: Real> FollowerMemory<T> {
    fn empty() -> Self {
        Self {
            last_q: Vector3::zeros(),
            have_q: false,
            prev_x: Vector3::zeros(),
            last_cmd: Vector3::zeros(),
        }
    }
}

/// The tick's work space, kept in the state so that a tick needs no large
/// arrays of its own. Every entry a tick uses (agents `0..n`), the same
/// tick has written first; entries from `n` to the capacity are never used.
#[derive(Clone, Debug)]
pub(super) struct Work<T: Real, const N: usize> {
    /// World Jacobians by agent (entry 0: the master's `J_m`).
    pub jac: [Matrix3<T>; N],
    /// Velocity estimates by agent (m/s).
    pub vel: [Vector3<T>; N],
    /// Law outputs by agent (m/s); scratch of the reference evaluation.
    pub u: [Vector3<T>; N],
    /// Positions with the leader at the reference `x_m` (m).
    pub pos_m: [Vector3<T>; N],
}
