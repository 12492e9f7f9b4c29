//! The paper's experiment with each follower running its own per-robot
//! controller, compared tick by tick with the centralised HITL loop.
//!
//! Both runs share the leader: the hand moves with the intention (no haptic
//! feedback, so the leader's path is the same in both). In the
//! **centralised** run, [`Hitl::tick`](crate::hitl::Hitl::tick) computes the followers' commands from
//! all end-effector positions in the world frame. In the **decentralised**
//! run each follower `i` runs an [`AgentController`] that only sees its
//! neighbours' offsets `p_j = R_iᵀ (x_j − x_i)` in its own body frame
//! (a frame yawed by `i · 40°`, to show that no common frame is needed),
//! possibly delayed by a number of ticks and possibly missing (dropouts);
//! it turns `u_i` back into the world frame with its own `R_i` and through
//! its own resolved rate. When a measurement does not arrive the robot
//! keeps using the last one it received, with its age growing; once that
//! age passes `max_age` the controller drops the neighbour from `u_i` (and
//! flags it), as it documents.
//!
//! With no delay and no dropouts the two runs are the same computation in
//! a different order, so they agree to rounding.

use nalgebra::{Rotation3, Vector3};

use super::scenario::{elbow_up, err};
use super::{HumanHand, HumanHandState, JointRatePlant, JointState, PaperScenario, Sinusoid};
use super::{SimError, WindowedStats};
use crate::formation::{AgentController, AgentState, NeighbourReading};
use crate::hitl::{FollowerReading, HitlInput};
use crate::math::Real;

/// A decentralised run: the scenario plus the measurement imperfections.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecentralizedScenario<T: Real> {
    /// The scenario (its `law` and `feedback` fields are ignored: law (9)
    /// with filtered rates, no feedback).
    pub base: PaperScenario<T>,
    /// Neighbour measurements arrive this many ticks late.
    pub delay_ticks: usize,
    /// Probability in `[0, 1]` that a neighbour reading is missing at a tick
    /// (a seeded, reproducible draw).
    pub dropout: f64,
    /// Readings older than this (s) are stale and dropped.
    pub max_age: T,
}

/// The comparison of the two runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecentralizedSummary<T: Real> {
    /// Largest distance between a follower's position in the two runs (m).
    pub max_divergence: T,
    /// Distance errors `(e01, e02, e12)` of the centralised run.
    pub central_distance: WindowedStats<T>,
    /// Distance errors of the decentralised run.
    pub decentral_distance: WindowedStats<T>,
    /// Neighbour readings dropped (missing or stale) in the decentralised
    /// run.
    pub dropped: u64,
}

const HISTORY: usize = 64;

/// A held neighbour reading: the offset and the tick it arrived.
type Held<T> = Option<(Vector3<T>, u64)>;

impl<T: Real> DecentralizedScenario<T> {
    /// Runs both loops side by side.
    ///
    /// # Errors
    /// [`SimError`] for bad parameters, or `delay_ticks ≥ 64`.
    pub fn run(&self) -> Result<DecentralizedSummary<T>, SimError> {
        let sc = &self.base;
        if self.delay_ticks >= HISTORY {
            return Err(SimError::NonPositive("history length above the delay"));
        }
        if !(0.0..=1.0).contains(&self.dropout) {
            return Err(SimError::Negative("dropout probability in [0, 1]"));
        }
        let rig = sc.rig()?;
        let law = sc.modified_law(rig.shape.clone())?;
        let controllers = [
            AgentController::<T, 2>::from_modified(&law, 1, self.max_age)
                .map_err(err("agent 1"))?,
            AgentController::<T, 2>::from_modified(&law, 2, self.max_age)
                .map_err(err("agent 2"))?,
        ];
        let mut agent_state = [AgentState::new(), AgentState::new()];
        let hitl = sc.hitl(law, rig.master, &rig.followers, sc.impedance_law()?)?;
        let rate = hitl.params().rate();
        let mut hitl_state = hitl.new_state();
        let frames = [
            Rotation3::from_axis_angle(&Vector3::z_axis(), T::of_f64(0.7)),
            Rotation3::from_axis_angle(&Vector3::z_axis(), T::of_f64(1.4)),
        ];

        let intention = Sinusoid::try_new(sc.offset, sc.amplitude, sc.omega, Vector3::zeros())?;
        let hand = HumanHand::try_new(sc.hand.0, sc.hand.1, sc.hand.2)?;
        let plant = JointRatePlant::try_new(Vector3::repeat(sc.joint_rate_limit), sc.actuator_lag)?;
        let mut central_d = WindowedStats::try_new(T::zero(), sc.transient_end, sc.duration)?;
        let mut decentral_d = central_d;

        let mut hand_s = HumanHandState {
            position: sc.offset,
            velocity: Vector3::zeros(),
        };
        let mut q_m = rig
            .master
            .ik_nearest(&hand_s.position, &elbow_up())
            .map_err(err("master start"))?;
        let mut central = [JointState::default(); 2];
        for (i, s) in central.iter_mut().enumerate() {
            s.q = rig.followers[i]
                .ik_nearest(&rig.x_ref[i + 1], &elbow_up())
                .map_err(err("follower start"))?;
        }
        let mut decentral = central;
        // Ring buffer of past tip positions [leader, f1, f2] (decentral run).
        let mut history = [[Vector3::zeros(); 3]; HISTORY];
        let mut rng = 0x2545_F491_4F6C_DD1Du64;
        let mut dropped = 0u64;
        // The last reading each robot received per slot, and when (tick).
        let mut last: [[Held<T>; 2]; 2] = [[None; 2]; 2];
        let mut max_div = T::zero();

        let steps = (sc.duration / sc.dt).round().as_f64() as u64;
        for step in 0..=steps {
            let t = T::of_f64(step as f64) * sc.dt;
            let x_des = intention.position(t);
            let v_des = intention.velocity(t);
            q_m = rig
                .master
                .ik_nearest(&hand_s.position, &q_m)
                .map_err(err("hand left the master's workspace"))?;
            let qd_m = rig
                .master
                .jacobian(&q_m)
                .try_inverse()
                .map(|ji| ji * hand_s.velocity)
                .unwrap_or_else(Vector3::zeros);
            let x_h = rig.master.fk(&q_m);

            // Centralised commands.
            let readings = [
                FollowerReading::fresh(central[0].q),
                FollowerReading::fresh(central[1].q),
            ];
            let out = hitl.tick(
                &mut hitl_state,
                &HitlInput {
                    q_master: q_m,
                    qd_master: qd_m,
                    master_age: 0,
                    followers: &readings,
                },
            );
            let de = out.distance_errors;
            central_d.push(t, &Vector3::new(de[0], de[1], de[2]));

            // Decentralised commands, each from the robot's own view.
            let tips = [
                x_h,
                rig.followers[0].fk(&decentral[0].q),
                rig.followers[1].fk(&decentral[1].q),
            ];
            let slot = (step as usize) % HISTORY;
            history[slot] = tips;
            let delayed = if (step as usize) >= self.delay_ticks {
                history[(slot + HISTORY - self.delay_ticks) % HISTORY]
            } else {
                history[(slot + HISTORY - step as usize) % HISTORY]
            };
            let delay = T::of_f64(self.delay_ticks as f64) * sc.dt;
            let mut qd_dec = [Vector3::zeros(); 2];
            for (i, ctl) in controllers.iter().enumerate() {
                let me = i + 1;
                let mut nb = [None; 2];
                for ((slot_reading, held), (agent, _edge)) in
                    nb.iter_mut().zip(last[i].iter_mut()).zip(ctl.slots())
                {
                    rng ^= rng << 13;
                    rng ^= rng >> 7;
                    rng ^= rng << 17;
                    let u = (rng >> 11) as f64 / (1u64 << 53) as f64;
                    if u >= self.dropout {
                        let offset = frames[i].inverse() * (delayed[agent] - tips[me]);
                        *held = Some((offset, step));
                    }
                    *slot_reading = held.map(|(offset, at)| NeighbourReading {
                        offset,
                        velocity: None,
                        age: delay + T::of_f64((step - at) as f64) * sc.dt,
                    });
                }
                let o = ctl
                    .compute(&mut agent_state[i], &nb)
                    .map_err(err("agent controller"))?;
                dropped += u64::from(o.dropped.count_ones());
                let u_world = frames[i] * o.u;
                let j = rig.followers[i].jacobian(&decentral[i].q);
                let (qd, _) = rig.followers[i]
                    .resolved_rate_with_jacobian(&j, &u_world, &rate)
                    .map_err(err("resolved rate"))?;
                qd_dec[i] = qd;
            }
            let z = |a: usize, b: usize| (tips[a] - tips[b]).norm();
            let dd = rig.shape.distances();
            decentral_d.push(
                t,
                &Vector3::new(z(0, 1) - dd[0], z(0, 2) - dd[1], z(1, 2) - dd[2]),
            );
            for i in 0..2 {
                max_div = max_div.max((out.positions[i + 1] - tips[i + 1]).norm());
            }

            hand_s = hand.step(&hand_s, sc.dt, &x_des, &v_des, &Vector3::zeros());
            for i in 0..2 {
                central[i] = plant.step(&central[i], sc.dt, &out.follower_rates[i + 1])?;
                decentral[i] = plant.step(&decentral[i], sc.dt, &qd_dec[i])?;
            }
        }
        Ok(DecentralizedSummary {
            max_divergence: max_div,
            central_distance: central_d,
            decentral_distance: decentral_d,
            dropped,
        })
    }
}
