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
