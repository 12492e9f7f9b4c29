//! The measured workloads, shared by the firmware image (counted under
//! QEMU) and the host counter (counted under callgrind), so both measure
//! the same code on the same data.
//!
//! The configuration is the paper's ([`PaperConfig::paper`], law (9)). [`setup`]
//! builds the [`Hitl`] once and primes it with [`PRIME_TICKS`] ticks of a
//! moving master (joint-space sinusoid) and followers that start a few
//! centimetres off the shape and integrate their commanded rates, so every
//! filter is primed and every output of the measured tick is non-trivial.
//! The per-piece workloads ([`fk_jacobian_elbow`], [`law_inputs`],
//! [`impedance_step`], [`resolved_rate`]) get the data of that same next
//! tick.
//!
//! Every workload is generic: the firmware runs it in `f32` (measured) and
//! in `f64` (the reference its result is checked against).

use hitl_formation::arm::{ElbowDims, RateOptions};
use hitl_formation::formation::{FormationLaw, LawInput, ModifiedLaw, ModifiedState};
use hitl_formation::hitl::{HitlOutput, HitlState};
use hitl_formation::impedance::ImpedanceOutput;
use hitl_formation::math::{sin_cos, sqrt};
use hitl_formation::{
    Real, arm::Arm3, hitl::FollowerReading, hitl::Hitl, hitl::HitlInput, impedance::Impedance,
    impedance::ImpedanceState,
};
use nalgebra::{Matrix3, Vector3};

use crate::paper::{PERIOD, PaperConfig};

/// Joint angles (rad) used by the per-call trig workloads: a spread over the
/// joint range `[-4π, 4π]`, all four quadrants.
pub const ANGLES: [f64; 16] = [
    0.0, 0.3, -0.7, 1.2, -1.9, 2.6, -3.1, 3.9, -4.4, 5.3, -6.0, 7.1, -8.2, 9.4, -10.8, 12.2,
];

/// Ticks run by [`setup`] before the measured one (the first only syncs the
/// master reference; the filters are primed from the second on).
pub const PRIME_TICKS: u32 = 20;

/// Elbow-up joint angles of the paper's start pose (tips on the prescribed
/// triangle): master, follower 1, follower 2.
const Q_START: [[f64; 3]; 3] = [
    [0.0, 1.441_244, -1.955_193],
    [2.427_502, 1.448_326, -1.963_297],
    [-2.427_502, 1.448_326, -1.963_297],
];

/// Off-shape start of the followers (rad), a few cm at the tips.
const Q_OFFSET: [[f64; 3]; 2] = [[0.08, -0.10, 0.12], [-0.06, 0.09, -0.10]];

/// Master motion in joint space: `q = q0 + A ∘ sin(ω t)`.
const MASTER_AMP: [f64; 3] = [0.30, 0.20, 0.25];
const MASTER_OMEGA: [f64; 3] = [6.0, 9.0, 7.5];

/// The formation law of the tick.
pub type Law<T> = ModifiedLaw<T, 3, 3>;
/// The law's state.
pub type LawState<T> = ModifiedState<T, 3, 3, 3>;
/// The HITL loop: 3 agents, 3 edges.
pub type Loop<T> = Hitl<T, Law<T>, 3, 3>;
/// Its state.
pub type LoopState<T> = HitlState<T, LawState<T>, 3>;
/// Its output.
pub type TickOutput<T> = HitlOutput<T, 3, 3>;

/// Everything the workloads need, built and primed once by [`setup`].
#[derive(Clone, Debug)]
pub struct Bench<T: Real> {
    /// The loop.
    pub hitl: Loop<T>,
    /// Its state after the priming ticks.
    pub state: LoopState<T>,
    /// Master joint positions of the measured tick.
    pub q_master: Vector3<T>,
    /// Master joint rates of the measured tick.
    pub qd_master: Vector3<T>,
    /// Follower readings of the measured tick.
    pub readings: [FollowerReading<T>; 2],
    /// The elbow dimensions (for the bare FK+J workload).
    pub elbow: ElbowDims<T>,
    /// A stand-alone copy of the law, primed on the same positions.
    pub law: Law<T>,
    /// Its state.
    pub law_state: LawState<T>,
    /// Positions of the measured tick: `[x_h, x_1, x_2]` (m).
    pub positions: [Vector3<T>; 3],
    /// Velocities of the measured tick (m/s).
    pub velocities: [Vector3<T>; 3],
    /// A stand-alone impedance state, primed on the same errors.
    pub imp_state: ImpedanceState<T>,
    /// The impedance input of the measured tick, `e = x_m − x_h` (m).
    pub e: Vector3<T>,
    /// Master Jacobian of the measured tick.
    pub j_master: Matrix3<T>,
    /// Follower 1's arm (a copy of the loop's).
    pub follower: Arm3<T>,
    /// Follower 1's Jacobian of the measured tick.
    pub j_follower: Matrix3<T>,
    /// Follower 1's task velocity in the measured tick (m/s).
    pub u_follower: Vector3<T>,
    /// Resolved-rate options.
    pub rate: RateOptions<T>,
}

fn v3<T: Real>(a: [f64; 3]) -> Vector3<T> {
    Vector3::new(T::of_f64(a[0]), T::of_f64(a[1]), T::of_f64(a[2]))
}

/// The times `k · PERIOD` (s) of ticks `0..=PRIME_TICKS`, converted to `T`
/// once; `from_fn` over a constant range folds to a table, so no `f64`
/// arithmetic runs (the `f32` image would do it in software).
fn tick_times<T: Real>() -> [T; PRIME_TICKS as usize + 1] {
    core::array::from_fn(|k| T::of_f64(k as f64 * PERIOD))
}

/// Master joint positions and rates at time `t` (s).
fn master_at<T: Real>(t: T) -> (Vector3<T>, Vector3<T>) {
    let mut q = v3::<T>(Q_START[0]);
    let mut qd = Vector3::zeros();
    for i in 0..3 {
        let (a, w) = (T::of_f64(MASTER_AMP[i]), T::of_f64(MASTER_OMEGA[i]));
        let (s, c) = sin_cos(w * t);
        q[i] += a * s;
        qd[i] = a * w * c;
    }
    (q, qd)
}

/// What [`build`] constructs: the loop and the stand-alone pieces.
pub struct Parts<T: Real> {
    /// The loop.
    pub hitl: Loop<T>,
    /// The follower arms (copies of the loop's).
    pub followers: [Arm3<T>; 2],
    /// The impedance law (a copy of the loop's).
    pub impedance: Impedance<T>,
    /// A stand-alone copy of the law.
    pub law: Law<T>,
}

/// The paper's loop built by the library's constructors, as a firmware
/// would at start-up: the arms, the formation and law (9), the impedance,
/// the parameters, the loop and a fresh state ([`PaperConfig::hitl`]). Only this
/// (not the priming in [`setup`], the harness's test drive) is the
/// construction that the Cortex-M4 count measures beside the tick. `None`
/// if a constructor refuses.
#[inline(never)]
pub fn build<T: Real>() -> Option<(Parts<T>, LoopState<T>, LawState<T>)> {
    let paper = PaperConfig::<T>::paper();
    let hitl = paper.hitl(paper.modified_law().ok()?).ok()?;
    let followers = *hitl.followers().first_chunk::<2>()?;
    let impedance = *hitl.impedance();
    let law = paper.modified_law().ok()?;
    let state = hitl.new_state();
    let law_state = law.new_state();
    let parts = Parts {
        hitl,
        followers,
        impedance,
        law,
    };
    Some((parts, state, law_state))
}

/// Builds the paper's loop ([`build`]) and primes it (see the module docs).
/// `None` if a constructor refuses or a priming tick faults.
#[inline(never)]
pub fn setup<T: Real>() -> Option<Bench<T>> {
    let f = T::of_f64;
    let times = tick_times::<T>();
    let (parts, mut state, mut law_state) = build::<T>()?;
    let Parts {
        hitl,
        followers,
        impedance,
        law,
    } = parts;
    let rate = hitl.params().rate();
    let mut imp_state = ImpedanceState::new();

    let mut q_f = [
        v3::<T>(Q_START[1]) + v3(Q_OFFSET[0]),
        v3::<T>(Q_START[2]) + v3(Q_OFFSET[1]),
    ];
    let mut last: Option<TickOutput<T>> = None;
    for &t in &times[..PRIME_TICKS as usize] {
        let (q_m, qd_m) = master_at::<T>(t);
        let readings = [
            FollowerReading::fresh(q_f[0]),
            FollowerReading::fresh(q_f[1]),
        ];
        let out = hitl.tick(
            &mut state,
            &HitlInput {
                q_master: q_m,
                qd_master: qd_m,
                master_age: 0,
                followers: &readings,
            },
        );
        if out.flags.fault.is_some() {
            return None;
        }
        // The stand-alone pieces see what the tick saw.
        let mut u = [Vector3::zeros(); 3];
        law.compute(&mut law_state, LawInput::positions(&out.positions), &mut u)
            .ok()?;
        let e = match &last {
            Some(prev) => prev.reference - out.positions[0],
            None => Vector3::zeros(),
        };
        let j_m = hitl.master().fk_jacobian(&q_m).1;
        impedance.step(&mut imp_state, &e, &j_m, None);
        for (q, qd) in q_f.iter_mut().zip(&out.follower_rates[1..]) {
            *q += qd * f(PERIOD);
        }
        last = Some(out);
    }
    let last = last?;

    // The measured tick's inputs and the pieces' data.
    let (q_master, qd_master) = master_at::<T>(times[PRIME_TICKS as usize]);
    let readings = [
        FollowerReading::fresh(q_f[0]),
        FollowerReading::fresh(q_f[1]),
    ];
    let (x_h, j_master) = hitl.master().fk_jacobian(&q_master);
    let (x1, j1) = followers[0].fk_jacobian(&q_f[0]);
    let (x2, j2) = followers[1].fk_jacobian(&q_f[1]);
    let positions = [x_h, x1, x2];
    let velocities = [
        j_master * qd_master,
        j1 * last.follower_rates[1],
        j2 * last.follower_rates[2],
    ];
    let mut u = [Vector3::zeros(); 3];
    law.compute(
        &mut law_state.clone(),
        LawInput::positions(&positions),
        &mut u,
    )
    .ok()?;
    Some(Bench {
        q_master,
        qd_master,
        readings,
        elbow: PaperConfig::elbow_dims(),
        e: last.reference - x_h,
        j_master,
        follower: followers[0],
        j_follower: j1,
        u_follower: u[1],
        positions,
        velocities,
        law,
        law_state,
        imp_state,
        rate,
        hitl,
        state,
    })
}

/// The whole HITL tick (master + 2 followers): 3 × FK+J, law (9) twice
/// (followers and master reference) on 3 edges, impedance and `Jᵀ F`,
/// 2 resolved-rate solves.
#[inline(never)]
pub fn tick<T: Real>(b: &Bench<T>, state: &mut LoopState<T>) -> TickOutput<T> {
    b.hitl.tick(state, &b.input())
}

/// The same tick through [`Hitl::tick_into`], which writes its output in
/// place (what firmware calls: no copy of the output).
#[inline(never)]
pub fn tick_into<T: Real>(b: &Bench<T>, state: &mut LoopState<T>, out: &mut TickOutput<T>) {
    b.hitl.tick_into(state, &b.input(), out);
}

impl<T: Real> Bench<T> {
    /// The tick's input: the bench's fresh master and follower readings.
    fn input(&self) -> HitlInput<'_, T> {
        HitlInput {
            q_master: self.q_master,
            qd_master: self.qd_master,
            master_age: 0,
            followers: &self.readings,
        }
    }
}

/// Elbow FK+J in the base frame ([`ElbowDims::fk_jacobian`]), follower 1's
/// joints.
#[inline(never)]
pub fn fk_jacobian_elbow<T: Real>(b: &Bench<T>) -> (Vector3<T>, Matrix3<T>) {
    b.elbow.fk_jacobian(&b.readings[0].q)
}

/// Elbow FK+J in the world, as the tick calls it ([`Arm3::fk_jacobian`]),
/// follower 1.
#[inline(never)]
pub fn fk_jacobian_arm<T: Real>(b: &Bench<T>) -> (Vector3<T>, Matrix3<T>) {
    b.follower.fk_jacobian(&b.readings[0].q)
}

/// One evaluation of law (9), filtered `ė`, on the 3 edges.
#[inline(never)]
pub fn law_inputs<T: Real>(b: &Bench<T>, state: &mut LawState<T>) -> [Vector3<T>; 3] {
    let mut u = [Vector3::zeros(); 3];
    let r = b.law.compute(
        state,
        LawInput::with_velocities(&b.positions, &b.velocities),
        &mut u,
    );
    if r.is_err() {
        u = [Vector3::repeat(T::of_f64(f64::NAN)); 3];
    }
    u
}

/// One impedance step: filters, `F = K e + D ė + M ë`, force limit,
/// `τ = J_mᵀ F`.
#[inline(never)]
pub fn impedance_step<T: Real>(b: &Bench<T>, state: &mut ImpedanceState<T>) -> ImpedanceOutput<T> {
    b.hitl.impedance().step(state, &b.e, &b.j_master, None)
}

/// One resolved-rate solve ([`Arm3::resolved_rate_with_jacobian`]) of
/// follower 1: singular values, inverse (or damped least squares), rate
/// scaling. NaN on error.
#[inline(never)]
pub fn resolved_rate<T: Real>(b: &Bench<T>) -> Vector3<T> {
    match b
        .follower
        .resolved_rate_with_jacobian(&b.j_follower, &b.u_follower, &b.rate)
    {
        Ok((qd, _)) => qd,
        Err(_) => Vector3::repeat(T::of_f64(f64::NAN)),
    }
}

/// Largest `|a_i − b_i|` in `f64` over two equally long sequences; infinite
/// when either has a NaN.
pub fn max_diff<'a, A: Real, B: Real>(
    a: impl IntoIterator<Item = &'a A>,
    b: impl IntoIterator<Item = &'a B>,
) -> f64 {
    let mut worst = 0.0f64;
    for (x, y) in a.into_iter().zip(b) {
        let d = x.as_f64() - y.as_f64();
        let d = if d < 0.0 { -d } else { d };
        // NaN compares false: make it the worst.
        worst = if d <= worst {
            worst
        } else if d > worst {
            d
        } else {
            f64::INFINITY
        };
    }
    worst
}

/// Largest difference between two tick outputs over the follower rates
/// (rad/s), the torque (N·m), the force (N), the positions, the reference
/// (m) and the task velocities (m/s); infinite when the flags differ.
pub fn tick_max_diff<A: Real, B: Real>(a: &TickOutput<A>, b: &TickOutput<B>) -> f64 {
    if a.flags != b.flags {
        return f64::INFINITY;
    }
    let va = a
        .follower_rates
        .iter()
        .chain(a.positions.iter())
        .chain(a.task_velocities.iter())
        .chain([&a.torque, &a.force, &a.reference]);
    let vb = b
        .follower_rates
        .iter()
        .chain(b.positions.iter())
        .chain(b.task_velocities.iter())
        .chain([&b.torque, &b.force, &b.reference]);
    let mut worst = 0.0f64;
    for (x, y) in va.zip(vb) {
        let d = max_diff(x.iter(), y.iter());
        worst = if d > worst || d.is_nan() { d } else { worst };
    }
    worst
}

/// `true` when a tick output is the nominal, non-trivial one the workloads
/// are meant to measure: no fault, every follower commanded, a force felt.
pub fn tick_is_live<T: Real>(o: &TickOutput<T>) -> bool {
    let tiny = T::of_f64(1e-4);
    o.flags.fault.is_none()
        && sqrt(o.follower_rates[1].norm_squared()) > tiny
        && sqrt(o.follower_rates[2].norm_squared()) > tiny
        && sqrt(o.force.norm_squared()) > tiny
}
