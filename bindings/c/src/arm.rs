//! One arm behind `hitl_arm_f32`/`hitl_arm_f64`: forward kinematics and
//! Jacobian on caller-owned arrays.

use hitl_formation::Real;
use hitl_formation::arm::Arm3;

use crate::config::v3;
use crate::hitl_arm_config;
use crate::status::Failure;

/// An arm in caller storage: opaque; its size and alignment are
/// `HITL_ARM_F32_SIZE`/`_ALIGN` (`_F64_` for `double`).
#[allow(non_camel_case_types)]
#[derive(Clone, Copy, Debug)]
pub struct hitl_arm<T: Real>(Arm3<T>);

impl<T: Real> hitl_arm<T> {
    /// The arm of `cfg`, validated.
    pub(crate) fn new(cfg: &hitl_arm_config<T>) -> Result<Self, Failure> {
        cfg.build_arm(c"arm").map(Self)
    }

    /// The tool position `p = FK(q)` (m, world frame) and the Jacobian
    /// `J = ∂p/∂q`, row-major (`J[r][c]` at `3 r + c`, m/rad or m/m).
    pub(crate) fn fk_jacobian(&self, q: &[T; 3], p: &mut [T; 3], j: &mut [T; 9]) {
        let (x, jac) = self.0.fk_jacobian(&v3(q));
        *p = [x.x, x.y, x.z];
        #[rustfmt::skip]
        let rows = [
            jac.m11, jac.m12, jac.m13,
            jac.m21, jac.m22, jac.m23,
            jac.m31, jac.m32, jac.m33,
        ];
        *j = rows;
    }
}
