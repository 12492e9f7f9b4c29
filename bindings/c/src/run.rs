//! The HITL loop behind `hitl_loop_f32`/`hitl_loop_f64`: built from a
//! [`hitl_config`], ticked on caller-owned input and output structs.

use hitl_formation::Real;
use hitl_formation::arm::RateOptions;
use hitl_formation::formation::{GradientLaw, ModifiedLaw};
use hitl_formation::hitl::{
    FollowerReading, Hitl, HitlFault, HitlFlags, HitlInput, HitlOutput, HitlStateOf,
};
use hitl_formation::impedance::Status;
use hitl_formation::nalgebra::Vector3;

use crate::config::{E, HITL_MAX_AGENTS, HITL_MAX_EDGES, HITL_MAX_FOLLOWERS, Law, N, v3};
use crate::hitl_config;
use crate::status::{Failure, hitl_status::*};

/// The loop and its state, for one of the two laws.
#[derive(Clone, Debug)]
enum Running<T: Real> {
    Gradient(
        Hitl<T, GradientLaw<T, N, E>, N, E>,
        HitlStateOf<T, GradientLaw<T, N, E>, N>,
    ),
    Modified(
        Hitl<T, ModifiedLaw<T, N, E>, N, E>,
        HitlStateOf<T, ModifiedLaw<T, N, E>, N>,
    ),
}

/// A HITL loop (configuration and state) in caller storage: opaque; its
/// size and alignment are `HITL_LOOP_F32_SIZE`/`_ALIGN` (`_F64_` for
/// `double`).
#[allow(non_camel_case_types)]
#[derive(Clone, Debug)]
pub struct hitl_loop<T: Real> {
    running: Running<T>,
    /// The library's output of the last tick, converted for C each tick.
    out: HitlOutput<T, N, E>,
}

/// One follower's reading.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hitl_follower_reading<T> {
    /// Joint positions (rad or m).
    pub q: [T; 3],
    /// Measured joint rates (rad/s or m/s), when `has_qd` is non-zero.
    pub qd: [T; 3],
    /// Non-zero when `qd` holds measured rates.
    pub has_qd: u32,
    /// Ticks since the reading was taken (0: this tick).
    pub age: u32,
}

/// The readings of one tick.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hitl_input<T> {
    /// Master joint positions (rad or m).
    pub q_master: [T; 3],
    /// Master joint rates (rad/s or m/s).
    pub qd_master: [T; 3],
    /// Ticks since the master reading was taken.
    pub master_age: u32,
    /// Follower readings given, `≤ HITL_MAX_FOLLOWERS` (the loop faults,
    /// safely, when it differs from its follower count).
    pub follower_count: u32,
    /// Follower `i`'s reading (agent `i + 1`).
    pub followers: [hitl_follower_reading<T>; HITL_MAX_FOLLOWERS],
}

/// [`hitl_flags::fault`]: the tick was nominal.
pub const HITL_FAULT_NONE: u32 = 0;
/// The number of follower readings differs from the followers'.
pub const HITL_FAULT_FOLLOWER_COUNT: u32 = 1;
/// The master's reading is NaN or infinite.
pub const HITL_FAULT_NON_FINITE_MASTER: u32 = 2;
/// The master's reading is older than `max_age`.
pub const HITL_FAULT_MASTER_STALE: u32 = 3;
/// The hand moved more than `max_master_step` in one tick.
pub const HITL_FAULT_MASTER_JUMP: u32 = 4;
/// The master's positions froze while its rates say it moves.
pub const HITL_FAULT_MASTER_FROZEN: u32 = 5;
/// A follower (`fault_agent`) has no usable position yet.
pub const HITL_FAULT_NO_FOLLOWER_POSITION: u32 = 6;
/// Kinematics came out non-finite (overflow).
pub const HITL_FAULT_KINEMATICS: u32 = 7;
/// The master reference left the float's range.
pub const HITL_FAULT_REFERENCE_OVERFLOW: u32 = 8;
/// The formation law refused its input.
pub const HITL_FAULT_LAW: u32 = 9;
/// The impedance law faulted.
pub const HITL_FAULT_IMPEDANCE: u32 = 10;
/// A fault this version does not know.
pub const HITL_FAULT_OTHER: u32 = 11;

/// [`hitl_flags::impedance`] bit: `F` was scaled to the force limit.
pub const HITL_IMPEDANCE_FORCE_SATURATED: u32 = 1;
/// Bit: the gravity torque alone exceeded a joint limit.
pub const HITL_IMPEDANCE_GRAVITY_CLAMPED: u32 = 2;
/// Bit: the torque change was scaled to the torque-rate limit.
pub const HITL_IMPEDANCE_RATE_LIMITED: u32 = 4;
/// Bit: the impedance faulted (force and torque zero).
pub const HITL_IMPEDANCE_FAULT: u32 = 8;
/// Bits `16 << i`: joint `i`'s torque limit was active.
pub const HITL_IMPEDANCE_TORQUE_LIMITED_0: u32 = 16;

/// What a tick flags beside its outputs; masks have bit `i` for agent `i`.
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hitl_flags {
    /// `HITL_FAULT_NONE`, or why the tick gave the safe output (zero torque
    /// and force, every follower rate zero).
    pub fault: u32,
    /// The agent of `HITL_FAULT_NO_FOLLOWER_POSITION`, else 0.
    pub fault_agent: u32,
    /// Agents whose reading was not used (stale, non-finite or a jump):
    /// they hold.
    pub stale: u64,
    /// Agents whose reading jumped.
    pub jumped: u64,
    /// Agents whose non-finite measured rates were replaced.
    pub rates_replaced: u64,
    /// Agents whose task velocity was scaled to the speed limit.
    pub speed_limited: u64,
    /// Agents whose joint rates were scaled to the rate limits.
    pub rate_limited: u64,
    /// Agents near a singularity (damped resolved rate).
    pub damped: u64,
    /// Edges of nearly coincident agents.
    pub collapsed_edges: u32,
    /// `HITL_IMPEDANCE_*` bits.
    pub impedance: u32,
}

/// The outputs of one tick (agent `i` at index `i`; index 0 the master).
#[allow(non_camel_case_types)]
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct hitl_output<T> {
    /// Joint-rate commands of the followers (rad/s or m/s); entry 0 zero.
    pub follower_rates: [[T; 3]; HITL_MAX_AGENTS],
    /// Master joint torques `τ = J_mᵀ F` (N·m).
    pub torque: [T; 3],
    /// The haptic force `F` on the hand (N, world frame).
    pub force: [T; 3],
    /// End-effector positions the law used (m, world frame).
    pub positions: [[T; 3]; HITL_MAX_AGENTS],
    /// The master reference `x_m` (m).
    pub reference: [T; 3],
    /// Task velocities the law commanded (m/s).
    pub task_velocities: [[T; 3]; HITL_MAX_AGENTS],
    /// Distance errors `|z_k| − d_k` (m).
    pub distance_errors: [T; HITL_MAX_EDGES],
    /// The formation potential `V` (m⁴, eq. 8).
    pub potential: T,
    /// The flags.
    pub flags: hitl_flags,
}

/// Field names of the follower arms, for refusals.
const FOLLOWER_FIELDS: [&core::ffi::CStr; HITL_MAX_FOLLOWERS] = [
    c"followers[0]",
    c"followers[1]",
    c"followers[2]",
    c"followers[3]",
    c"followers[4]",
];

impl<T: Real> hitl_loop<T> {
    /// The loop of `cfg`, validated.
    pub(crate) fn new(cfg: &hitl_config<T>) -> Result<Self, Failure> {
        let law = cfg.law.build_law(cfg.formation.build_formation()?)?;
        let master = cfg.master.build_arm(c"master")?;
        let count = cfg.follower_count as usize;
        if count > HITL_MAX_FOLLOWERS {
            return Err(Failure::new(HITL_ERR_LENGTH, c"follower_count"));
        }
        let mut followers = [master; HITL_MAX_FOLLOWERS];
        for ((arm, c), field) in followers
            .iter_mut()
            .zip(&cfg.followers)
            .zip(FOLLOWER_FIELDS)
            .take(count)
        {
            *arm = c.build_arm(field)?;
        }
        let followers = followers.get(..count).unwrap_or_default();
        let impedance = cfg.impedance.build_impedance()?;
        let running = match law {
            Law::Gradient(law) => {
                let hitl = cfg.build(Hitl::builder(law, master, followers, impedance))?;
                let state = hitl.new_state();
                Running::Gradient(hitl, state)
            }
            Law::Modified(law) => {
                let hitl = cfg.build(Hitl::builder(law, master, followers, impedance))?;
                let state = hitl.new_state();
                Running::Modified(hitl, state)
            }
        };
        Ok(Self {
            running,
            out: HitlOutput::new(),
        })
    }

    /// One tick of `input` into `out`; refused only for a follower count
    /// above the capacity.
    pub(crate) fn tick(
        &mut self,
        input: &hitl_input<T>,
        out: &mut hitl_output<T>,
    ) -> Result<(), Failure> {
        let count = input.follower_count as usize;
        let readings: [FollowerReading<T>; HITL_MAX_FOLLOWERS] =
            core::array::from_fn(|i| reading(&input.followers[i]));
        let Some(followers) = readings.get(..count) else {
            return Err(Failure::new(HITL_ERR_LENGTH, c"input.follower_count"));
        };
        let input = HitlInput {
            q_master: v3(&input.q_master),
            qd_master: v3(&input.qd_master),
            master_age: input.master_age,
            followers,
        };
        match &mut self.running {
            Running::Gradient(h, s) => h.tick_into(s, &input, &mut self.out),
            Running::Modified(h, s) => h.tick_into(s, &input, &mut self.out),
        }
        write_output(&self.out, out);
        Ok(())
    }

    /// Restarts the loop's state: the next tick syncs `x_m` to the hand.
    pub(crate) fn reset(&mut self) {
        match &mut self.running {
            Running::Gradient(h, s) => *s = h.new_state(),
            Running::Modified(h, s) => *s = h.new_state(),
        }
    }
}

impl<T: Real> hitl_config<T> {
    /// The builder's parameters from the config (zeros as documented), and
    /// the build.
    fn build<L>(
        &self,
        b: hitl_formation::hitl::HitlBuilder<'_, T, L, N, E>,
    ) -> Result<Hitl<T, L, N, E>, Failure>
    where
        L: hitl_formation::formation::FormationLaw<T, 3>
            + AsRef<hitl_formation::formation::Formation<T, N, E>>,
    {
        let zero = T::zero();
        let mut b = b
            .leak(self.leak)
            .max_age(self.max_age)
            .freeze_ticks(self.freeze_ticks);
        if self.period != zero {
            b = b.period(self.period);
        }
        if self.speed_limit != zero {
            b = b.speed_limit(self.speed_limit);
        }
        if self.max_master_step != zero {
            b = b.max_master_step(self.max_master_step);
        }
        if self.max_follower_step != zero {
            b = b.max_follower_step(self.max_follower_step);
        }
        let mut rate = RateOptions::default();
        if self.rate_sigma0 != zero {
            rate.sigma0 = self.rate_sigma0;
        }
        if self.rate_lambda_max != zero {
            rate.lambda_max = self.rate_lambda_max;
        }
        b = b.rate(rate);
        if self.allow_unstable != 0 {
            b = b.allow_unstable();
        }
        b.build().map_err(|e| Failure::library(c"hitl", e))
    }
}

fn reading<T: Real>(r: &hitl_follower_reading<T>) -> FollowerReading<T> {
    FollowerReading {
        q: v3(&r.q),
        qd: (r.has_qd != 0).then(|| v3(&r.qd)),
        age: r.age,
    }
}

fn arr<T: Real>(v: &Vector3<T>) -> [T; 3] {
    [v.x, v.y, v.z]
}

fn write_output<T: Real>(o: &HitlOutput<T, N, E>, out: &mut hitl_output<T>) {
    for (c, v) in out.follower_rates.iter_mut().zip(&o.follower_rates) {
        *c = arr(v);
    }
    for (c, v) in out.positions.iter_mut().zip(&o.positions) {
        *c = arr(v);
    }
    for (c, v) in out.task_velocities.iter_mut().zip(&o.task_velocities) {
        *c = arr(v);
    }
    out.torque = arr(&o.torque);
    out.force = arr(&o.force);
    out.reference = arr(&o.reference);
    out.distance_errors = o.distance_errors;
    out.potential = o.potential;
    out.flags = flags(&o.flags);
}

fn flags(f: &HitlFlags) -> hitl_flags {
    let (fault, fault_agent) = fault_code(f.fault);
    hitl_flags {
        fault,
        fault_agent,
        stale: f.stale,
        jumped: f.jumped,
        rates_replaced: f.rates_replaced,
        speed_limited: f.speed_limited,
        rate_limited: f.rate_limited,
        damped: f.damped,
        collapsed_edges: u32::try_from(f.collapsed_edges).unwrap_or(u32::MAX),
        impedance: impedance_bits(&f.impedance),
    }
}

/// The fault's code and agent: the one mapping of the library's faults.
fn fault_code(f: Option<HitlFault>) -> (u32, u32) {
    let code = match f {
        None => HITL_FAULT_NONE,
        Some(HitlFault::FollowerCount { .. }) => HITL_FAULT_FOLLOWER_COUNT,
        Some(HitlFault::NonFiniteMaster) => HITL_FAULT_NON_FINITE_MASTER,
        Some(HitlFault::MasterStale) => HITL_FAULT_MASTER_STALE,
        Some(HitlFault::MasterJump) => HITL_FAULT_MASTER_JUMP,
        Some(HitlFault::MasterFrozen) => HITL_FAULT_MASTER_FROZEN,
        Some(HitlFault::NoFollowerPosition(a)) => {
            let agent = u32::try_from(a).unwrap_or(u32::MAX);
            return (HITL_FAULT_NO_FOLLOWER_POSITION, agent);
        }
        Some(HitlFault::Kinematics) => HITL_FAULT_KINEMATICS,
        Some(HitlFault::ReferenceOverflow) => HITL_FAULT_REFERENCE_OVERFLOW,
        Some(HitlFault::Law(_)) => HITL_FAULT_LAW,
        Some(HitlFault::Impedance(_)) => HITL_FAULT_IMPEDANCE,
        Some(_) => HITL_FAULT_OTHER,
    };
    (code, 0)
}

fn impedance_bits(s: &Status) -> u32 {
    let bit = |on: bool, b: u32| if on { b } else { 0 };
    let mut bits = bit(s.force_saturated, HITL_IMPEDANCE_FORCE_SATURATED)
        | bit(s.gravity_clamped, HITL_IMPEDANCE_GRAVITY_CLAMPED)
        | bit(s.rate_limited, HITL_IMPEDANCE_RATE_LIMITED)
        | bit(s.fault.is_some(), HITL_IMPEDANCE_FAULT);
    for (i, &on) in s.torque_limited.iter().enumerate() {
        bits |= bit(on, HITL_IMPEDANCE_TORQUE_LIMITED_0 << i);
    }
    bits
}

/// The message of [`crate::hitl_fault_message`].
pub(crate) fn fault_message(code: u32) -> &'static core::ffi::CStr {
    match code {
        HITL_FAULT_NONE => c"no fault",
        HITL_FAULT_FOLLOWER_COUNT => c"follower readings differ from the followers in number",
        HITL_FAULT_NON_FINITE_MASTER => c"master reading is not finite",
        HITL_FAULT_MASTER_STALE => c"master reading is stale",
        HITL_FAULT_MASTER_JUMP => c"master reading jumped",
        HITL_FAULT_MASTER_FROZEN => c"master reading is frozen",
        HITL_FAULT_NO_FOLLOWER_POSITION => c"a follower has no valid position yet",
        HITL_FAULT_KINEMATICS => c"kinematics gave a non-finite result",
        HITL_FAULT_REFERENCE_OVERFLOW => c"the master reference left the float's range",
        HITL_FAULT_LAW => c"the formation law refused its input",
        HITL_FAULT_IMPEDANCE => c"the impedance law faulted",
        HITL_FAULT_OTHER => c"a fault this version does not name",
        _ => c"unknown fault",
    }
}
