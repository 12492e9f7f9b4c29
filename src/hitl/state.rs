//! [`HitlState`]: what the loop remembers between ticks.

use nalgebra::{Matrix3, Vector3};

use crate::formation::FormationLaw;
use crate::impedance::ImpedanceState;
use crate::math::Real;

/// The mutable state of a [`Hitl`](super::Hitl) loop, from
/// [`Hitl::new_state`](super::Hitl::new_state).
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
/// // The whole triangle 1 cm up: on the shape, at rest.
/// let up = x0.map(|x| x + Vector3::new(0.0, 0.0, 0.01));
/// let readings = [FollowerReading::fresh(q(up[1])), FollowerReading::fresh(q(up[2]))];
/// let input = HitlInput {
///     q_master: q(up[0]),
///     qd_master: Vector3::zeros(),
///     master_age: 0,
///     followers: &readings,
/// };
/// // Two loops of one configuration, each with its own state.
/// let (mut a, mut b) = (hitl.new_state(), hitl.new_state());
/// hitl.tick(&mut a, &input);
/// assert!((a.reference() - up[0]).norm() < 1e-12); // the first tick syncs x_m to the hand
/// assert_eq!(b.reference(), Vector3::zeros()); // b has not ticked
/// hitl.tick(&mut b, &input);
/// assert_eq!(a.reference(), b.reference());
/// # Ok::<(), hitl_formation::Error>(())
/// ```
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
