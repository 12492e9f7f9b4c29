//! The pieces of a closed-loop run that the scenarios share: the models of
//! the leader, the hand and the follower plants, the bodies they move, the
//! start at rest on the prescribed shape, the passive master following
//! the hand and one tick of the loop.

use hitl_formation::Real;
use hitl_formation::arm::Arm3;
use hitl_formation::formation::{Formation, FormationLaw};
use hitl_formation::hitl::{FollowerReading, HitlInput, HitlOutput, HitlStateOf};
use hitl_workloads::PaperHitl;
use nalgebra::{Matrix3, Vector3};

use crate::error::positive;
use crate::{
    HumanHand, HumanHandState, JointRatePlant, JointState, PaperScenario, SimError, Sinusoid,
};

/// The models of a run, validated once.
pub(crate) struct Models<T: Real> {
    /// The leader's intention `x_des(t)`.
    pub(crate) intention: Sinusoid<T>,
    /// The hand holding the master's handle.
    pub(crate) hand: HumanHand<T>,
    /// Every follower's plant.
    pub(crate) plant: JointRatePlant<T>,
}

impl<T: Real> Models<T> {
    /// The models of `sc`, and checks of its period and duration.
    pub(crate) fn new(sc: &PaperScenario<T>) -> Result<Self, SimError> {
        let c = &sc.config;
        let intention = Sinusoid::try_new(c.offset, sc.amplitude, sc.omega, Vector3::zeros())?;
        let hand = HumanHand::try_new(sc.hand.0, sc.hand.1, sc.hand.2)?;
        let plant = JointRatePlant::try_new(Vector3::repeat(c.joint_rate_limit), sc.actuator_lag)?;
        positive(c.period, "period")?;
        positive(sc.duration, "duration")?;
        Ok(Self {
            intention,
            hand,
            plant,
        })
    }
}

/// The number of ticks after the first: `duration / period`, rounded.
pub(crate) fn steps<T: Real>(sc: &PaperScenario<T>) -> u64 {
    (sc.duration / sc.config.period).round().as_f64() as u64
}

/// The "elbow up" joints nearest which the arms start (rad).
pub(crate) fn elbow_up<T: Real>() -> Vector3<T> {
    Vector3::new(T::zero(), T::of_f64(0.6), T::of_f64(-1.2))
}

const FOLLOWER: [&str; 2] = ["follower 1", "follower 2"];

/// What the plants move: the hand (= the master's tip), the master's joints
/// and the followers' joints.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bodies<T: Real> {
    pub(crate) hand: HumanHandState<T>,
    pub(crate) q_master: Vector3<T>,
    pub(crate) followers: [JointState<T>; 2],
}

impl<T: Real> Bodies<T> {
    /// At rest on the prescribed shape: the hand at the offset, every arm's
    /// joints by inverse kinematics of its tip (the elbow-up branch).
    pub(crate) fn at_rest(
        sc: &PaperScenario<T>,
        master: &Arm3<T>,
        followers: &[Arm3<T>],
    ) -> Result<Self, SimError> {
        let tips = sc.config.tips();
        let hand = HumanHandState {
            position: tips[0],
            velocity: Vector3::zeros(),
        };
        let q_master = master
            .ik_nearest(&hand.position, &elbow_up())
            .map_err(|_| unreachable("master", T::zero()))?;
        let mut joints = [JointState::default(); 2];
        for (i, (s, arm)) in joints.iter_mut().zip(followers).enumerate() {
            s.q = arm
                .ik_nearest(&tips[i + 1], &elbow_up())
                .map_err(|_| unreachable(FOLLOWER[i], T::zero()))?;
        }
        Ok(Self {
            hand,
            q_master,
            followers: joints,
        })
    }

    /// The passive master follows the hand at time `t` (s): its joints by
    /// inverse kinematics nearest the last ones, its rates
    /// `q̇_m = J_m⁻¹ ṗ` (zero at a singular Jacobian). Returns `q̇_m` and
    /// `J_m`.
    pub(crate) fn follow_hand(
        &mut self,
        master: &Arm3<T>,
        t: T,
    ) -> Result<(Vector3<T>, Matrix3<T>), SimError> {
        self.q_master = master
            .ik_nearest(&self.hand.position, &self.q_master)
            .map_err(|_| unreachable("master", t))?;
        let j_m = master.jacobian(&self.q_master);
        let qd_m = j_m
            .try_inverse()
            .map(|ji| ji * self.hand.velocity)
            .unwrap_or_else(Vector3::zeros);
        Ok((qd_m, j_m))
    }

    /// The followers' joint readings, fresh.
    pub(crate) fn readings(&self) -> [FollowerReading<T>; 2] {
        [
            FollowerReading::fresh(self.followers[0].q),
            FollowerReading::fresh(self.followers[1].q),
        ]
    }
}

fn unreachable<T: Real>(arm: &'static str, t: T) -> SimError {
    SimError::Unreachable { arm, t: t.as_f64() }
}

/// One tick of the loop at time `t` (s): the master follows the hand, the
/// loop reads the master's and the followers' joints. Returns the output and
/// the master's Jacobian.
pub(crate) fn tick<T: Real, L>(
    hitl: &PaperHitl<T, L>,
    state: &mut HitlStateOf<T, L, 3>,
    bodies: &mut Bodies<T>,
    t: T,
) -> Result<(HitlOutput<T, 3, 3>, Matrix3<T>), SimError>
where
    L: FormationLaw<T, 3> + AsRef<Formation<T, 3, 3>>,
{
    let (qd_m, j_m) = bodies.follow_hand(hitl.master(), t)?;
    let readings = bodies.readings();
    let out = hitl.tick(
        state,
        &HitlInput {
            q_master: bodies.q_master,
            qd_master: qd_m,
            master_age: 0,
            followers: &readings,
        },
    );
    Ok((out, j_m))
}
