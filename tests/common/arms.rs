//! Arm presets of the tests and the arms and law of the small HITL rig.

use super::{t, v3};
use hitl_formation::arm::{Arm3, ElbowDims, JointLimits, Kinematics};
use hitl_formation::formation::{DifferenceFilter, Formation, ModifiedLaw, RateSource};
use hitl_formation::{Real, graph::Graph};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// The elbow of the arm tests: shoulder height `d1` = 0.3 m, upper arm
/// `a2` = 0.4 m, forearm `a3` = 0.35 m.
pub fn elbow_dims<T: Real>() -> ElbowDims<T> {
    ElbowDims {
        d1: t(0.3),
        a2: t(0.4),
        a3: t(0.35),
    }
}

/// That elbow at the world origin, without joint limits.
pub fn elbow<T: Real>() -> Arm3<T> {
    Arm3::try_new(
        Kinematics::Elbow(elbow_dims()),
        Isometry3::identity(),
        JointLimits::unbounded(),
    )
    .unwrap()
}

/// The HITL rig's elbow (`d1` = 0.1 m, `a2` = `a3` = 0.2 m) with its base
/// at `base`, joints within `±q_max` rad and rates within 2 rad/s.
pub fn rig_elbow<T: Real>(base: Vector3<T>, q_max: f64) -> Arm3<T> {
    Arm3::try_new(
        Kinematics::Elbow(ElbowDims {
            d1: t(0.1),
            a2: t(0.2),
            a3: t(0.2),
        }),
        Isometry3::from_parts(Translation3::from(base), UnitQuaternion::identity()),
        JointLimits::try_new(
            Vector3::repeat(t(-q_max)),
            Vector3::repeat(t(q_max)),
            Vector3::repeat(t(2.0)),
        )
        .unwrap(),
    )
    .unwrap()
}

/// The arms of the small HITL rig: the master at the origin, the followers
/// on either side, and the joint positions of the three on the shape.
pub struct RigArms<T: Real> {
    pub master: Arm3<T>,
    pub followers: [Arm3<T>; 2],
    /// Joint positions on the shape: master, follower 1, follower 2.
    pub q0: [Vector3<T>; 3],
}

/// The rig's arms with joints within `±q_max` rad: the tool points at
/// `(0.2, 0, 0.2)`, `(0.3, ∓0.12, 0.2)` m, each the IK solution nearest
/// to `q = (0, 0.6, −1.2)` rad.
pub fn rig_arms<T: Real>(q_max: f64) -> RigArms<T> {
    let master = rig_elbow::<T>(Vector3::zeros(), q_max);
    let followers = [
        rig_elbow::<T>(v3(0.45, -0.25, 0.0), q_max),
        rig_elbow::<T>(v3(0.45, 0.25, 0.0), q_max),
    ];
    let targets = [
        v3::<T>(0.2, 0.0, 0.2),
        v3(0.3, -0.12, 0.2),
        v3(0.3, 0.12, 0.2),
    ];
    let up = v3::<T>(0.0, 0.6, -1.2);
    let q0 = [
        master.ik_nearest(&targets[0], &up).unwrap(),
        followers[0].ik_nearest(&targets[1], &up).unwrap(),
        followers[1].ik_nearest(&targets[2], &up).unwrap(),
    ];
    RigArms {
        master,
        followers,
        q0,
    }
}

/// The rig's law (9): the shape of the arms' tool points at `q0`, gains
/// δ = 200, η = 60, the rate from the difference filter (1 ms period,
/// 50 rad/s cut-off), the master (agent 0) leading.
pub fn rig_law<T: Real>(arms: &RigArms<T>) -> ModifiedLaw<T, 3, 3> {
    let x = [
        arms.master.fk(&arms.q0[0]),
        arms.followers[0].fk(&arms.q0[1]),
        arms.followers[1].fk(&arms.q0[2]),
    ];
    let shape = Formation::from_reference(Graph::<3, 3>::triangle().unwrap(), &x).unwrap();
    ModifiedLaw::uniform(
        shape,
        t(200.0),
        t(60.0),
        RateSource::Filtered(DifferenceFilter::try_new(t(1e-3), t(50.0)).unwrap()),
    )
    .unwrap()
    .with_leaders(&[0])
    .unwrap()
}
