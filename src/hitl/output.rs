//! [`HitlOutput`]: the commands and diagnostics of one tick.

use nalgebra::Vector3;

use crate::math::Real;

use super::HitlFlags;

/// The outputs and diagnostics of one tick, from [`Hitl::tick`] or written
/// by [`Hitl::tick_into`] into a buffer made once with
/// [`HitlOutput::new`].
///
/// [`Hitl::tick`]: super::Hitl::tick
/// [`Hitl::tick_into`]: super::Hitl::tick_into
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
/// // Follower 1 is 10 cm too far out along x: edges 0–1 and 1–2 too long.
/// let mut x = x0;
/// x[1].x += 0.1;
/// let readings = [FollowerReading::fresh(q(x[1])), FollowerReading::fresh(q(x[2]))];
/// let input = HitlInput {
///     q_master: q(x[0]),
///     qd_master: Vector3::zeros(),
///     master_age: 0,
///     followers: &readings,
/// };
/// let mut out = HitlOutput::new(); // made once, overwritten by every tick
/// let mut state = hitl.new_state();
/// hitl.tick_into(&mut state, &input, &mut out);
/// assert_eq!(out, hitl.tick(&mut hitl.new_state(), &input)); // the same, by value
///
/// assert!((out.positions[1] - x[1]).norm() < 1e-12); // FK of the reading
/// assert!((out.distance_errors[0] - 0.1).abs() < 1e-12); // |z_0| − d_0, m
/// assert!(out.task_velocities[1].x < 0.0); // law (6) pulls it back in x…
/// assert!(out.follower_rates[1][2] < 0.0); // …through q3, the x joint (m/s)
/// assert_eq!(out.follower_rates[0], Vector3::zeros()); // the master is not driven
/// # Ok::<(), hitl_formation::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HitlOutput<T: Real, const N: usize, const E: usize> {
    /// Joint-rate commands, by agent (entry 0, the master, is zero).
    pub follower_rates: [Vector3<T>; N],
    /// Master joint torques `τ` (N·m).
    pub torque: Vector3<T>,
    /// The haptic force `F` (N) rendered on the hand.
    pub force: Vector3<T>,
    /// End-effector positions by agent (m); entry 0 is `x_h`. Zero on a
    /// fault, like every diagnostic.
    pub positions: [Vector3<T>; N],
    /// The master reference `x_m` (m) after the tick.
    pub reference: Vector3<T>,
    /// The followers' task velocities `u_i` (m/s) after the speed limit.
    pub task_velocities: [Vector3<T>; N],
    /// Distance errors `|z_k| − d_k` (m) by edge; saturated at the type's
    /// largest finite value should `|z_k|` overflow.
    pub distance_errors: [T; E],
    /// The potential `V` (m⁴, eq. 8) of the actual formation; saturated at
    /// the type's largest finite value when `V` is beyond the type's range
    /// (e.g. agents `10¹⁰` m apart in `f32`, where the law's output is
    /// still finite).
    pub potential: T,
    /// Flags.
    pub flags: HitlFlags,
}

impl<T: Real, const N: usize, const E: usize> HitlOutput<T, N, E> {
    /// An output with every value zero and no flag: a buffer for
    /// [`Hitl::tick_into`](super::Hitl::tick_into), which overwrites every
    /// field.
    ///
    /// ```
    /// use hitl_formation::hitl::HitlOutput;
    ///
    /// let out = HitlOutput::<f32, 3, 3>::new();
    /// assert_eq!(out, HitlOutput::default());
    /// assert!(out.flags.is_nominal() && out.potential == 0.0);
    /// ```
    pub fn new() -> Self {
        Self {
            follower_rates: [Vector3::zeros(); N],
            torque: Vector3::zeros(),
            force: Vector3::zeros(),
            positions: [Vector3::zeros(); N],
            reference: Vector3::zeros(),
            task_velocities: [Vector3::zeros(); N],
            distance_errors: [T::zero(); E],
            potential: T::zero(),
            flags: HitlFlags::default(),
        }
    }
}

impl<T: Real, const N: usize, const E: usize> Default for HitlOutput<T, N, E> {
    /// [`HitlOutput::new`].
    fn default() -> Self {
        Self::new()
    }
}
