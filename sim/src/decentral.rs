//! The paper's experiment with each follower running its own per-robot
//! controller, compared tick by tick with the centralised HITL loop.
//!
//! Both runs share the leader: the hand moves with the intention (no haptic
//! feedback, so the leader's path is the same in both). In the
//! **centralised** run, [`Hitl::tick`](hitl_formation::hitl::Hitl::tick)
//! computes the followers' commands from all end-effector positions in the
//! world frame. In the **decentralised** run each follower `i` runs an
//! [`AgentController`] that only sees its neighbours' offsets
//! `p_j = R_iᵀ (x_j − x_i)` in its own body frame (a frame yawed by
//! `i · 0.7` rad, about `i · 40°`, to show that no common frame is needed),
//! possibly delayed by a number of ticks and possibly missing (dropouts);
//! it turns `u_i` back into the world frame with its own `R_i` and through
//! its own resolved rate. When a measurement does not arrive the robot
//! keeps using the last one it received, with its age growing; once that
//! age passes `max_age` the controller drops the neighbour from `u_i` (and
//! flags it), as it documents.
//!
//! With no delay and no dropouts the two runs are the same computation in
//! a different order, so they agree to rounding.

use hitl_formation::Real;
use hitl_formation::arm::{Arm3, RateOptions};
use hitl_formation::formation::{
    AgentController, AgentState, Formation, ModifiedLaw, NeighbourReading,
};
use hitl_formation::hitl::{HitlOutput, HitlStateOf};
use hitl_workloads::PaperHitl;
use nalgebra::{Rotation3, Vector3};

use crate::run::{Bodies, Models, steps, tick};
use crate::{JointState, PaperScenario, SimError, WindowedStats};

/// A decentralised run: the scenario plus the measurement imperfections.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecentralizedScenario<T: Real> {
    /// The scenario (its `law`, `feedback` and `rest_after` fields are
    /// ignored: law (9) with filtered rates, no feedback, the leader moving
    /// throughout).
    pub base: PaperScenario<T>,
    /// Neighbour measurements arrive this many ticks late (at most 63).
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

/// Ticks of tip positions the measurement channel remembers; a delay must
/// be shorter.
const HISTORY: usize = 64;

/// The seed of the dropout draws.
const SEED: u64 = 0x2545_F491_4F6C_DD1D;

/// The yaw of follower `i`'s body frame about the world `z` axis (rad).
const YAW: [f64; 2] = [0.7, 1.4];

/// A held neighbour reading: the offset (m, robot frame) and the tick it
/// arrived.
type Held<T> = Option<(Vector3<T>, u64)>;

/// The decentralised loop's view of one tick.
struct Tick<T: Real> {
    /// The tick's index.
    step: u64,
    /// The tip positions of this tick, `[leader, follower 1, follower 2]`
    /// (m, world frame).
    tips: [Vector3<T>; 3],
    /// The tip positions as the delayed measurements report them (m).
    delayed: [Vector3<T>; 3],
}

/// The measurement channel between the robots: past tip positions and the
/// seeded dropout draws.
struct Channel<T: Real> {
    /// Ring buffer of past tips, `[leader, follower 1, follower 2]` (m).
    history: [[Vector3<T>; 3]; HISTORY],
    /// The state of the xorshift64 generator of the dropout draws.
    rng: u64,
}

impl<T: Real> Channel<T> {
    fn new() -> Self {
        Self {
            history: [[Vector3::zeros(); 3]; HISTORY],
            rng: SEED,
        }
    }

    /// Records the tips of tick `step` and returns the tick's view: the
    /// tips `delay` ticks old, or the first tick's before `delay` ticks
    /// have passed.
    fn record(&mut self, step: u64, tips: [Vector3<T>; 3], delay: usize) -> Tick<T> {
        let slot = (step as usize) % HISTORY;
        self.history[slot] = tips;
        let back = delay.min(step as usize);
        Tick {
            step,
            tips,
            delayed: self.history[(slot + HISTORY - back) % HISTORY],
        }
    }

    /// One xorshift64 draw, uniform in `[0, 1)` on 53 bits.
    fn draw(&mut self) -> f64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A follower of the decentralised run: its controller in its own frame,
/// the controller's memory, its joints and the last reading per slot.
struct Robot<T: Real> {
    controller: AgentController<T, 2>,
    state: AgentState<T, 2>,
    /// `R_i`: the body frame's orientation in the world frame.
    frame: Rotation3<T>,
    joints: JointState<T>,
    held: [Held<T>; 2],
}

impl<T: Real> Robot<T> {
    /// Follower `agent` (1 or 2) of `law`, at rest at `joints`.
    fn new(
        law: &ModifiedLaw<T, 3, 3>,
        agent: usize,
        max_age: T,
        joints: JointState<T>,
    ) -> Result<Self, SimError> {
        let yaw = T::of_f64(YAW[agent - 1]);
        Ok(Self {
            controller: AgentController::from_modified(law, agent, max_age)
                .map_err(hitl_formation::Error::from)?,
            state: AgentState::new(),
            frame: Rotation3::from_axis_angle(&Vector3::z_axis(), yaw),
            joints,
            held: [None; 2],
        })
    }

    /// The robot's neighbour readings at this tick: per slot, the delayed
    /// offset `R_iᵀ (x_j − x_i)` unless the draw drops it, else the last
    /// one held; each aged by the delay plus the ticks since it arrived.
    fn readings(
        &mut self,
        me: usize,
        tick: &Tick<T>,
        channel: &mut Channel<T>,
        dropout: f64,
        (delay, dt): (T, T),
    ) -> [Option<NeighbourReading<T, 3>>; 2] {
        let mut nb = [None; 2];
        let slots = nb.iter_mut().zip(self.held.iter_mut());
        for ((reading, held), (agent, _edge)) in slots.zip(self.controller.slots()) {
            if channel.draw() >= dropout {
                let offset = self.frame.inverse() * (tick.delayed[agent] - tick.tips[me]);
                *held = Some((offset, tick.step));
            }
            *reading = held.map(|(offset, at)| NeighbourReading {
                offset,
                velocity: None,
                age: delay + T::of_f64((tick.step - at) as f64) * dt,
            });
        }
        nb
    }

    /// The robot's joint rates from `readings` (rad/s): `u_i` of its
    /// controller, turned into the world frame by `R_i`, through its own
    /// resolved rate. Returns them with the number of neighbours dropped.
    fn rates(
        &mut self,
        arm: &Arm3<T>,
        rate: &RateOptions<T>,
        readings: &[Option<NeighbourReading<T, 3>>; 2],
        t: T,
    ) -> Result<(Vector3<T>, u64), SimError> {
        let step = |error| SimError::Step {
            t: t.as_f64(),
            error,
        };
        let o = self
            .controller
            .compute(&mut self.state, readings)
            .map_err(|e| step(e.into()))?;
        let u_world = self.frame * o.u;
        let j = arm.jacobian(&self.joints.q);
        let (qd, _) = arm
            .resolved_rate_with_jacobian(&j, &u_world, rate)
            .map_err(|e| step(e.into()))?;
        Ok((qd, u64::from(o.dropped.count_ones())))
    }
}

impl<T: Real> DecentralizedSummary<T> {
    /// An empty comparison over the scenario's windows.
    fn new(sc: &PaperScenario<T>) -> Result<Self, SimError> {
        let w = WindowedStats::try_new(T::zero(), sc.transient_end, sc.duration)?;
        Ok(Self {
            max_divergence: T::zero(),
            central_distance: w,
            decentral_distance: w,
            dropped: 0,
        })
    }

    /// Adds one tick at time `t` (s): the central loop's output, the
    /// decentralised tips and the prescribed distances `d_k` (m).
    fn push(&mut self, t: T, central: &HitlOutput<T, 3, 3>, tips: &[Vector3<T>; 3], d: &[T]) {
        let de = central.distance_errors;
        self.central_distance
            .push(t, &Vector3::new(de[0], de[1], de[2]));
        let z = |a: usize, b: usize| (tips[a] - tips[b]).norm();
        self.decentral_distance.push(
            t,
            &Vector3::new(z(0, 1) - d[0], z(0, 2) - d[1], z(1, 2) - d[2]),
        );
        for (x_central, x_decentral) in central.positions[1..].iter().zip(&tips[1..]) {
            let gap = (x_central - x_decentral).norm();
            self.max_divergence = self.max_divergence.max(gap);
        }
    }
}

/// The two loops side by side, validated and at rest on the shape.
struct Run<'a, T: Real> {
    sc: &'a DecentralizedScenario<T>,
    hitl: PaperHitl<T, ModifiedLaw<T, 3, 3>>,
    hitl_state: HitlStateOf<T, ModifiedLaw<T, 3, 3>, 3>,
    models: Models<T>,
    /// The hand, the master and the centralised followers.
    bodies: Bodies<T>,
    robots: [Robot<T>; 2],
    channel: Channel<T>,
}

impl<T: Real> DecentralizedScenario<T> {
    /// Runs both loops side by side.
    ///
    /// # Errors
    /// [`SimError`] for bad parameters (`delay_ticks` ≥ 64, `dropout`
    /// outside `[0, 1]`, the scenario's), or when an arm cannot follow.
    pub fn run(&self) -> Result<DecentralizedSummary<T>, SimError> {
        let mut run = self.start()?;
        let mut summary = DecentralizedSummary::new(&self.base)?;
        for step in 0..=steps(&self.base) {
            run.step(step, &mut summary)?;
        }
        Ok(summary)
    }

    fn check(&self) -> Result<(), SimError> {
        if self.delay_ticks >= HISTORY {
            return Err(SimError::OutOfRange {
                name: "delay_ticks",
                value: self.delay_ticks as f64,
                min: 0.0,
                max: (HISTORY - 1) as f64,
            });
        }
        if !(0.0..=1.0).contains(&self.dropout) {
            return Err(SimError::OutOfRange {
                name: "dropout",
                value: self.dropout,
                min: 0.0,
                max: 1.0,
            });
        }
        Ok(())
    }

    /// Both loops at rest on the prescribed shape: the paper's loop with
    /// law (9), and a controller per follower from the same law.
    fn start(&self) -> Result<Run<'_, T>, SimError> {
        self.check()?;
        let sc = &self.base;
        let hitl = sc.config.hitl(sc.config.modified_law()?)?;
        let models = Models::new(sc)?;
        let bodies = Bodies::at_rest(sc, hitl.master(), hitl.followers())?;
        let [j1, j2] = bodies.followers;
        let robots = [
            Robot::new(hitl.law(), 1, self.max_age, j1)?,
            Robot::new(hitl.law(), 2, self.max_age, j2)?,
        ];
        Ok(Run {
            sc: self,
            hitl_state: hitl.new_state(),
            hitl,
            models,
            bodies,
            robots,
            channel: Channel::new(),
        })
    }
}

impl<T: Real> Run<'_, T> {
    /// Tick `step`: the master follows the hand, both loops compute their
    /// commands from the same leader, the summary takes the tick, and the
    /// hand and all four follower plants advance over the period.
    fn step(&mut self, step: u64, summary: &mut DecentralizedSummary<T>) -> Result<(), SimError> {
        let dt = self.sc.base.config.period;
        let t = T::of_f64(step as f64) * dt;
        let (central, _) = tick(&self.hitl, &mut self.hitl_state, &mut self.bodies, t)?;
        let x_h = self.hitl.master().fk(&self.bodies.q_master);
        let followers = self.hitl.followers();
        let tips = [
            x_h,
            followers[0].fk(&self.robots[0].joints.q),
            followers[1].fk(&self.robots[1].joints.q),
        ];
        let tick = self.channel.record(step, tips, self.sc.delay_ticks);
        let qd = self.decentral(&tick, t)?;
        summary.dropped += qd[0].1 + qd[1].1;
        let shape: &Formation<T, 3, 3> = self.hitl.law().as_ref();
        summary.push(t, &central, &tips, shape.distances());
        self.advance(t, &central, [qd[0].0, qd[1].0])
    }

    /// The decentralised commands, each from the robot's own view, with
    /// the readings dropped per robot.
    fn decentral(&mut self, tick: &Tick<T>, t: T) -> Result<[(Vector3<T>, u64); 2], SimError> {
        let dt = self.sc.base.config.period;
        let delay = T::of_f64(self.sc.delay_ticks as f64) * dt;
        let rate = self.hitl.params().rate();
        let mut out = [(Vector3::zeros(), 0); 2];
        let arms = self.hitl.followers();
        for (i, (robot, arm)) in self.robots.iter_mut().zip(arms).enumerate() {
            let nb = robot.readings(i + 1, tick, &mut self.channel, self.sc.dropout, (delay, dt));
            out[i] = robot.rates(arm, &rate, &nb, t)?;
        }
        Ok(out)
    }

    /// The hand and the plants over one period from time `t` (s): the
    /// hand towards the intention with no force on it, each follower of
    /// either run under its command.
    fn advance(
        &mut self,
        t: T,
        central: &HitlOutput<T, 3, 3>,
        qd_dec: [Vector3<T>; 2],
    ) -> Result<(), SimError> {
        let dt = self.sc.base.config.period;
        let (x_des, v_des) = (
            self.models.intention.position(t),
            self.models.intention.velocity(t),
        );
        let b = &mut self.bodies;
        b.hand = self
            .models
            .hand
            .step(&b.hand, dt, &x_des, &v_des, &Vector3::zeros());
        let plant = &self.models.plant;
        for (i, robot) in self.robots.iter_mut().enumerate() {
            b.followers[i] = plant.step(&b.followers[i], dt, &central.follower_rates[i + 1])?;
            robot.joints = plant.step(&robot.joints, dt, &qd_dec[i])?;
        }
        Ok(())
    }
}
