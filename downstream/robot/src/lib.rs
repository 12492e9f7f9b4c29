//! A firmware-like user of `hitl-formation`: the controller of a master arm
//! and two follower arms carrying a triangle under law (9), with haptic
//! feedback to the human on the master, in `f32` and without `std`.
//!
//! Written from the crate's documentation only (the `hitl` module's
//! example, the `arm`, `formation` and `impedance` docs). A firmware's main
//! loop would own one [`Controller`], read the joint encoders, call
//! [`Controller::tick`] once per period and send the torques and joint
//! rates of its [`HitlOutput`] to the drives.

#![no_std]

use hitl_formation::arm::{DhChain, DhConvention, DhJoint, ElbowDims};
use hitl_formation::hitl::{FollowerReading, HitlInput, HitlOutput, HitlStateOf};
use hitl_formation::nalgebra::{Isometry3, Matrix4, Vector3};
use hitl_formation::prelude::*;

/// The tick period `T` (s): a 1 kHz loop.
pub const PERIOD: f32 = 1e-3;

/// The law of this controller: law (9) over three agents and three edges.
pub type Law = ModifiedLaw<f32, 3, 3>;

/// Where the three end-effectors start (m, world frame): agent 0 is the
/// master's hand, agents 1 and 2 the followers'. Their distances are the
/// shape the followers keep.
pub const START: [[f32; 3]; 3] = [[0.2, 0.0, 0.2], [0.3, -0.12, 0.2], [0.3, 0.12, 0.2]];

/// The joint-space seed of the start configuration: elbow up.
pub const ELBOW_UP: [f32; 3] = [0.0, 0.6, -1.2];

/// The arms: a master elbow arm at the origin (closed form), and two
/// follower elbow arms given as standard DH chains on bases given as
/// homogeneous matrices, 0.45 m ahead and 0.25 m to each side.
pub fn arms() -> Result<(Arm3<f32>, [Arm3<f32>; 2]), Error> {
    // Shoulder height 0.1 m, upper arm and forearm 0.2 m, ≤ 2 rad/s.
    let limits = JointLimits::rates(Vector3::repeat(2.0))?;
    let dims = ElbowDims {
        d1: 0.1,
        a2: 0.2,
        a3: 0.2,
    };
    let master = Arm3::try_new(Kinematics::Elbow(dims), Isometry3::identity(), limits)?;
    let chain = DhChain::try_new(
        DhConvention::Standard,
        [
            DhJoint::Revolute {
                a: 0.0,
                alpha: core::f32::consts::FRAC_PI_2,
                d: 0.1,
                offset: 0.0,
            },
            DhJoint::Revolute {
                a: 0.2,
                alpha: 0.0,
                d: 0.0,
                offset: 0.0,
            },
            DhJoint::Revolute {
                a: 0.2,
                alpha: 0.0,
                d: 0.0,
                offset: 0.0,
            },
        ],
        Vector3::zeros(),
    )?;
    let follower = |y: f32| {
        #[rustfmt::skip]
        let base = Matrix4::new(
            1.0, 0.0, 0.0, 0.45,
            0.0, 1.0, 0.0, y,
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
        );
        Arm3::try_from_homogeneous(Kinematics::Dh(chain), &base, limits)
    };
    Ok((master, [follower(-0.25)?, follower(0.25)?]))
}

/// The joint positions of the start configuration, by agent.
pub fn start_joints(
    master: &Arm3<f32>,
    followers: &[Arm3<f32>; 2],
) -> Result<[Vector3<f32>; 3], Error> {
    let seed = Vector3::from(ELBOW_UP);
    Ok([
        master.ik_nearest(&Vector3::from(START[0]), &seed)?,
        followers[0].ik_nearest(&Vector3::from(START[1]), &seed)?,
        followers[1].ik_nearest(&Vector3::from(START[2]), &seed)?,
    ])
}

/// The HITL loop with its state and one output buffer, all in fixed
/// storage.
pub struct Controller {
    hitl: Hitl<f32, Law, 3, 3>,
    state: HitlStateOf<f32, Law, 3>,
    out: HitlOutput<f32, 3, 3>,
}

impl Controller {
    /// The loop of the documented example: law (9) with `δ = 200`,
    /// `η = 60` and `ė` filtered at 50 rad/s; impedance (13) with
    /// `K = 300 N/m`, `D = 3 N·s/m`, `ė` filtered at 200 rad/s and
    /// `|F| ≤ 10 N`; a leak `k_c = 0.5 1/s` and a follower speed limit of
    /// 0.5 m/s. The shape is the distances between the hands at the start
    /// configuration.
    pub fn new() -> Result<Self, Error> {
        let (master, followers) = arms()?;
        let q0 = start_joints(&master, &followers)?;
        let x0 = [
            master.fk(&q0[0]),
            followers[0].fk(&q0[1]),
            followers[1].fk(&q0[2]),
        ];
        let shape = Formation::from_reference(Graph::triangle()?, &x0)?;
        let rate = RateSource::Filtered(DifferenceFilter::try_new(PERIOD, 50.0)?);
        let law = ModifiedLaw::uniform(shape, 200.0, 60.0, rate)?.with_leaders(&[0])?;
        let impedance = Impedance::builder(PERIOD, 200.0)
            .stiffness_diagonal(Vector3::repeat(300.0))
            .damping_diagonal(Vector3::repeat(3.0))
            .force_limit(10.0)
            .build()?;
        let hitl = Hitl::builder(law, master, &followers, impedance)
            .leak(0.5)
            .speed_limit(0.5)
            .build()?;
        let state = hitl.new_state();
        Ok(Self {
            hitl,
            state,
            out: HitlOutput::new(),
        })
    }

    /// The loop's configuration.
    pub fn hitl(&self) -> &Hitl<f32, Law, 3, 3> {
        &self.hitl
    }

    /// One tick: the master's joint positions and rates (rad, rad/s) and the
    /// followers' joint positions, all read this tick. Returns the output
    /// buffer, overwritten: `torque` for the master's drives (N·m),
    /// `follower_rates[i]` for follower `i`'s joint-rate loop (rad/s).
    pub fn tick(
        &mut self,
        q_master: Vector3<f32>,
        qd_master: Vector3<f32>,
        q_followers: [Vector3<f32>; 2],
    ) -> &HitlOutput<f32, 3, 3> {
        let readings = q_followers.map(FollowerReading::fresh);
        let input = HitlInput {
            q_master,
            qd_master,
            master_age: 0,
            followers: &readings,
        };
        self.hitl.tick_into(&mut self.state, &input, &mut self.out);
        &self.out
    }
}
