//! The full HITL tick (`src/hitl/`): a [`Hitl`] built from arbitrary
//! arms (kinematics, bases, limits), formations, laws, gains, impedance and
//! parameters, then several ticks on arbitrary readings (NaN, ±∞,
//! subnormal and huge joints and rates, arbitrary ages, wrong follower
//! counts, frozen and jumping masters).
//!
//! Invariants: no panic; a rejected configuration gives exactly the first
//! documented [`HitlError`] that applies; every output of every tick is
//! finite; on a fault the output is the safe one (zero torque, zero force,
//! every follower rate zero); the documented faults come when they must
//! (follower count, non-finite master, stale master); follower rates are
//! within the arms' joint-rate limits; `|F|` is within the impedance's
//! force limit; a follower flagged stale has zero rate, and a follower is
//! flagged stale exactly when its reading is non-finite, too old, or a
//! jump; a follower is flagged as a jump exactly when its fresh reading's
//! end-effector is more than `max_follower_step` from its previous fresh
//! reading's (tracked by the harness: [`Prev`]).

use hitl_formation::arm::{
    Arm3, ElbowDims, GravityModel, JointLimits, Kinematics, LinkMass, RateOptions,
};
use hitl_formation::formation::{
    DifferenceFilter, ExactSolver, FormationLaw, GradientLaw, ModifiedLaw, RateSource,
    VelocityLimit,
};
use hitl_formation::impedance::Impedance;
use hitl_formation::{
    Real, formation::Formation, graph::Graph, hitl::FollowerReading, hitl::Hitl, hitl::HitlBuilder,
    hitl::HitlError, hitl::HitlFault, hitl::HitlInput, hitl::HitlOutput,
};
use nalgebra::{Isometry3, Vector3};

use crate::arm::{base, kinematics, limits};
use crate::bytes::{Bytes, all_finite, norm64};

/// The loop's parameters as the harness draws them, before the builder
/// validates them.
#[derive(Clone, Copy, Debug)]
struct Params<T> {
    period: T,
    leak: T,
    speed_limit: Option<T>,
    rate: RateOptions<T>,
    max_age: u32,
    max_master_step: T,
    max_follower_step: T,
    freeze_ticks: u32,
}

impl<T: Real> Params<T> {
    /// The builder's defaults at `period`.
    fn new(period: T) -> Self {
        Self {
            period,
            leak: T::zero(),
            speed_limit: None,
            rate: RateOptions::default(),
            max_age: 10,
            max_master_step: period * T::of_f64(5.0),
            max_follower_step: period * T::of_f64(5.0),
            freeze_ticks: 50,
        }
    }

    /// Every parameter set on the builder.
    fn set<'a, L>(&self, b: HitlBuilder<'a, T, L, N, E>) -> HitlBuilder<'a, T, L, N, E>
    where
        L: FormationLaw<T, 3> + AsRef<Formation<T, N, E>>,
    {
        let b = b
            .period(self.period)
            .leak(self.leak)
            .rate(self.rate)
            .max_age(self.max_age)
            .max_master_step(self.max_master_step)
            .max_follower_step(self.max_follower_step)
            .freeze_ticks(self.freeze_ticks);
        match self.speed_limit {
            Some(v) => b.speed_limit(v),
            None => b,
        }
    }
}

/// Agent capacity (master + up to 3 followers).
const N: usize = 4;
/// Edge capacity.
const E: usize = 6;

/// The harness.
pub fn run(data: &[u8]) {
    let mut b = Bytes::new(data);
    if b.bool() {
        run_typed::<f64>(&mut b);
    } else {
        run_typed::<f32>(&mut b);
    }
}

/// An arm from arbitrary bytes; a rejected one is replaced by a small
/// elbow arm at an arbitrary moderate base so the ticks still run.
fn arm<T: Real>(b: &mut Bytes, slot: usize) -> Arm3<T> {
    let kin = kinematics::<T>(b);
    let lim = limits::<T>(b);
    let base = base::<T>(b);
    Arm3::try_new(kin, base, lim).unwrap_or_else(|_| {
        let f = T::of_f64;
        Arm3::try_new(
            Kinematics::Elbow(ElbowDims {
                d1: f(0.1),
                a2: f(0.2),
                a3: f(0.2),
            }),
            Isometry3::translation(f(0.4 * slot as f64), f(0.2 * slot as f64), f(0.0)),
            JointLimits::try_new(
                Vector3::repeat(f(-4.0)),
                Vector3::repeat(f(4.0)),
                Vector3::repeat(f(2.0)),
            )
            .expect("valid limits"),
        )
        .expect("valid arm")
    })
}

fn scalar<T: Real>(b: &mut Bytes, hi: f64) -> T {
    if b.below(8) == 0 {
        b.real()
    } else {
        b.positive(hi)
    }
}

fn graph(b: &mut Bytes, n: usize) -> Option<Graph<N, E>> {
    match (n, b.below(3)) {
        (2, _) => Graph::from_edges(2, &[(0, 1)]).ok(),
        (3, _) => Graph::triangle().ok(),
        (_, 0) => Graph::square_with_diagonal().ok(),
        (_, 1) => Graph::complete(n).ok(),
        _ => Graph::triangulated_strip(n).ok(),
    }
}

fn run_typed<T: Real>(b: &mut Bytes) {
    let n = 2 + b.below(N - 1);
    let master = arm::<T>(b, 0);
    let arms: Vec<Arm3<T>> = (1..n).map(|i| arm::<T>(b, i)).collect();
    // Nominal joint positions of every agent, mostly moderate.
    let q0: Vec<Vector3<T>> = (0..n)
        .map(|_| {
            if b.below(8) == 0 {
                b.vec3()
            } else {
                b.vector_moderate()
            }
        })
        .collect();
    let Some(g) = graph(b, n) else { return };
    let shape = if b.below(4) == 0 {
        let d: Vec<T> = (0..g.edge_count()).map(|_| scalar(b, 1.0)).collect();
        Formation::<T, N, E>::from_distances(g, &d).ok()
    } else {
        let x: Vec<Vector3<T>> = (0..n)
            .map(|a| {
                let arm = if a == 0 { &master } else { &arms[a - 1] };
                arm.fk(&q0[a])
            })
            .collect();
        Formation::<T, N, E>::from_reference(g, &x).ok()
    };
    let Some(shape) = shape else { return };
    let leaders: Vec<usize> = match b.below(8) {
        0 => vec![],
        1 => vec![0, 1 + b.below(n - 1)],
        2 => vec![b.below(n)],
        _ => vec![0],
    };

    let period: T = scalar(b, 0.01);
    let mut params = Params::new(period);
    params.leak = if b.bool() { scalar(b, 5.0) } else { T::zero() };
    params.speed_limit = match b.below(3) {
        0 => None,
        1 => Some(b.real()),
        _ => Some(b.positive(2.0)),
    };
    if b.below(4) == 0 {
        params.rate = RateOptions {
            sigma0: scalar(b, 0.1),
            lambda_max: scalar(b, 0.1),
        };
    }
    params.max_age = match b.below(4) {
        0 => u32::from(b.u8()) << (b.below(4) * 8),
        _ => u32::from(b.u8() % 8),
    };
    if b.below(4) != 0 {
        params.max_master_step = scalar(b, 0.1);
    }
    if b.below(4) != 0 {
        params.max_follower_step = scalar(b, 0.1);
    }
    params.freeze_ticks = match b.below(4) {
        0 => u32::from(b.u8()),
        _ => u32::from(b.u8() % 5),
    };

    // Impedance: mostly at the tick period, with a force limit.
    let imp_period = if b.below(8) == 0 { b.real() } else { period };
    let cutoff = T::of_f64(2.0 * (f64::from(b.u8()) + 1.0) / 256.0) / imp_period;
    let diag = |b: &mut Bytes, hi: f64| Vector3::from_fn(|_, _| scalar::<T>(b, hi));
    let mut builder = Impedance::builder(imp_period, cutoff)
        .stiffness_diagonal(diag(b, 1000.0))
        .damping_diagonal(diag(b, 20.0));
    if b.bool() {
        builder = builder.mass_diagonal(diag(b, 0.1));
    }
    if b.below(4) != 0 {
        builder = builder.force_limit(scalar(b, 20.0));
    }
    if b.bool() {
        builder = builder.torque_limits(diag(b, 10.0));
    }
    if b.below(4) == 0 {
        builder = builder.torque_rate_limit(diag(b, 1000.0));
    }
    let Ok(imp) = builder.build() else { return };
    let gravity = if b.below(4) == 0 {
        let link = |b: &mut Bytes| LinkMass {
            mass: scalar(b, 3.0),
            com: if b.below(8) == 0 {
                b.vec3()
            } else {
                b.vector_moderate() * T::of_f64(0.05)
            },
        };
        GravityModel::try_with_standard_gravity([link(b), link(b), link(b)]).ok()
    } else {
        None
    };
    // Sometimes one arm too few or too many.
    let fol: &[Arm3<T>] = match b.below(16) {
        0 => &arms[..arms.len() - 1],
        _ => &arms,
    };
    let extra;
    let fol = if b.below(16) == 0 {
        extra = [fol, &[master]].concat();
        &extra[..]
    } else {
        fol
    };

    let delta = scalar::<T>(b, 100.0);
    match b.below(4) {
        0 => {
            let Ok(law) = GradientLaw::uniform(shape.clone(), delta) else {
                return;
            };
            let law = law.clone().with_leaders(&leaders).unwrap_or(law);
            build_and_drive(b, law, master, fol, imp, gravity, params, &q0);
        }
        k => {
            let eta = scalar::<T>(b, 60.0);
            let rate = match k {
                1 => RateSource::Measured,
                2 => match DifferenceFilter::try_new(period, scalar(b, 100.0)) {
                    Ok(f) => RateSource::Filtered(f),
                    Err(_) => RateSource::Measured,
                },
                _ => RateSource::Exact(ExactSolver::default()),
            };
            let Ok(law) = ModifiedLaw::uniform(shape.clone(), delta, eta, rate) else {
                return;
            };
            let law = law.clone().with_leaders(&leaders).unwrap_or(law);
            build_and_drive(b, law, master, fol, imp, gravity, params, &q0);
        }
    }
}

/// The error `HitlBuilder::build` must give, by its documented order of
/// checks.
fn expected_error<T: Real, L: FormationLaw<T, 3>>(
    law: &L,
    fol: &[Arm3<T>],
    imp: &Impedance<T>,
    p: &Params<T>,
) -> Option<HitlError> {
    let n = law.agent_count();
    if n > N.min(64) {
        return Some(HitlError::TooManyAgents {
            agents: n,
            capacity: N.min(64),
        });
    }
    if n == 0 {
        return Some(HitlError::Leaders(0));
    }
    if fol.len() + 1 != n {
        return Some(HitlError::FollowerCount {
            expected: n - 1,
            got: fol.len(),
        });
    }
    if !law.is_leader(0) {
        return Some(HitlError::Leaders(0));
    }
    if let Some(a) = (1..n).find(|&a| law.is_leader(a)) {
        return Some(HitlError::Leaders(a));
    }
    // `None` when `v` passes: finite, `≥ 0`, and `> 0` when `strict`, with
    // a finite square when `squared`.
    let bad = |name, v: T, strict: bool, squared: bool| {
        if !v.finite() {
            Some(HitlError::NonFinite(name))
        } else if v < T::zero() || (strict && v == T::zero()) {
            Some(if strict {
                HitlError::NotPositive(name)
            } else {
                HitlError::Negative(name)
            })
        } else if squared && !(v * v).finite() {
            Some(HitlError::OutOfRange(name))
        } else {
            None
        }
    };
    let checks = [
        bad("period", p.period, true, false),
        // A positive period whose reciprocal overflows is out of range.
        (p.period > T::zero() && p.period.finite() && !(T::one() / p.period).finite())
            .then_some(HitlError::OutOfRange("period")),
        bad("leak", p.leak, false, false),
        bad("max_master_step", p.max_master_step, true, true),
        bad("max_follower_step", p.max_follower_step, true, true),
        bad("rate.sigma0", p.rate.sigma0, true, false),
        bad("rate.lambda_max", p.rate.lambda_max, true, false),
        p.speed_limit.and_then(|v| {
            bad("speed_limit", v, true, true).or(VelocityLimit::try_new(v)
                .is_err()
                .then_some(HitlError::OutOfRange("speed_limit")))
        }),
    ];
    if let Some(e) = checks.into_iter().flatten().next() {
        return Some(e);
    }
    let differs = |t: T| (t - p.period).abs() > p.period * T::of_f64(1e-6);
    if differs(imp.period()) {
        return Some(HitlError::PeriodMismatch("impedance"));
    }
    if law.sample_period().is_some_and(differs) {
        return Some(HitlError::PeriodMismatch("law"));
    }
    None
}

#[allow(clippy::too_many_arguments)]
fn build_and_drive<T, L>(
    b: &mut Bytes,
    law: L,
    master: Arm3<T>,
    fol: &[Arm3<T>],
    imp: Impedance<T>,
    gravity: Option<GravityModel<T>>,
    params: Params<T>,
    q0: &[Vector3<T>],
) where
    T: Real,
    L: FormationLaw<T, 3> + AsRef<Formation<T, N, E>>,
{
    let expected = expected_error(&law, fol, &imp, &params);
    let builder = params.set(Hitl::<T, L, N, E>::builder(law, master, fol, imp));
    let built = match gravity {
        Some(g) => builder.gravity(g).build(),
        None => builder.build(),
    };
    let hitl = match built {
        Ok(h) => {
            assert_eq!(expected, None, "accepted, but expected {expected:?}");
            h
        }
        // Valid parameters may still give a sampled loop the certificate
        // refuses at the tick period (the only refusal not predicted here).
        Err(HitlError::Unstable { .. }) if expected.is_none() => return,
        Err(e) => {
            assert_eq!(Some(e), expected, "rejected with {e:?}");
            return;
        }
    };
    let n = fol.len() + 1;
    let p = *hitl.params();
    let mut s = hitl.new_state();
    // `tick_into` on a second state, into one output reused for every tick:
    // it must give what `tick` gives (nothing left over from a tick before).
    let mut s_into = hitl.new_state();
    let mut reused = hitl.tick(
        &mut hitl.new_state(),
        &HitlInput {
            q_master: q0[0],
            qd_master: Vector3::zeros(),
            master_age: 0,
            followers: &[],
        },
    );
    let mut prev = vec![Prev::None; n - 1];
    let mut q_m = q0[0];
    let mut q_f: Vec<Vector3<T>> = q0[1..].to_vec();
    let dq = b.vector_moderate::<T, 3>() * T::of_f64(1e-3);
    for _ in 0..1 + b.below(24) {
        // Master: mostly a smooth motion; sometimes frozen, jumping, or an
        // arbitrary reading.
        let mut qd_m = dq / p.period();
        match b.below(8) {
            0 => {
                q_m = b.vec3();
                qd_m = b.vec3();
            }
            1 => {} // frozen: same joints, rates say it moves
            2 => q_m += b.vector_moderate::<T, 3>(),
            3 => qd_m = Vector3::zeros(),
            _ => q_m += dq,
        }
        let master_age = match b.below(8) {
            0 => u32::from(b.u8()) << (b.below(4) * 8),
            1 => u32::MAX,
            _ => 0,
        };
        // Followers: near their nominal joints, sometimes arbitrary, with
        // arbitrary rates and ages.
        let mut readings: Vec<FollowerReading<T>> = Vec::with_capacity(N);
        for q in q_f.iter_mut() {
            let r = match b.below(8) {
                0 => b.vec3(),
                1 => *q,
                _ => {
                    *q += b.vector_moderate::<T, 3>() * T::of_f64(1e-3);
                    *q
                }
            };
            let qd = match b.below(4) {
                0 => None,
                1 => Some(b.vec3()),
                _ => Some(b.vector_moderate()),
            };
            let age = match b.below(8) {
                0 => u32::from(b.u8()) << (b.below(4) * 8),
                1 => p.max_age().saturating_add(1),
                _ => 0,
            };
            readings.push(FollowerReading { q: r, qd, age });
        }
        let count = match b.below(16) {
            0 => b.below(N + 1),
            _ => n - 1,
        };
        while readings.len() < count {
            readings.push(FollowerReading::fresh(b.vec3()));
        }
        readings.truncate(count);
        let input = HitlInput {
            q_master: q_m,
            qd_master: qd_m,
            master_age,
            followers: &readings,
        };
        let out = hitl.tick(&mut s, &input);
        hitl.tick_into(&mut s_into, &input, &mut reused);
        assert_eq!(
            reused, out,
            "tick_into into a reused output differs from tick"
        );
        check(&hitl, &input, &out, &mut prev);
    }
}

/// The harness's model of a follower's jump reference: its previous fresh
/// reading's end-effector position.
#[derive(Clone, Copy, Debug)]
enum Prev<T: Real> {
    /// No fresh reading yet: the next is not checked.
    None,
    /// The end-effector position of the previous fresh reading.
    At(Vector3<T>),
    /// A tick faulted partway through the followers: not known until the
    /// follower's next fresh reading on a tick that gets past them.
    Unknown,
}

fn check<T, L>(
    hitl: &Hitl<T, L, N, E>,
    input: &HitlInput<'_, T>,
    out: &HitlOutput<T, N, E>,
    prev: &mut [Prev<T>],
) where
    T: Real,
    L: FormationLaw<T, 3> + AsRef<Formation<T, N, E>>,
{
    let p = hitl.params();
    let n = hitl.followers().len() + 1;
    // Every output finite.
    let fields: [(&str, &[Vector3<T>]); 6] = [
        ("follower_rates", &out.follower_rates),
        ("positions", &out.positions),
        ("task_velocities", &out.task_velocities),
        ("torque", core::slice::from_ref(&out.torque)),
        ("force", core::slice::from_ref(&out.force)),
        ("reference", core::slice::from_ref(&out.reference)),
    ];
    for (name, vs) in fields {
        assert!(
            vs.iter().all(all_finite),
            "non-finite {name} (fault {:?}): {vs:?}",
            out.flags.fault
        );
    }
    assert!(
        out.distance_errors.iter().all(|d| d.finite()),
        "non-finite distance_errors: {:?} at {:?}",
        out.distance_errors,
        out.positions
    );
    assert!(
        out.potential.finite(),
        "non-finite potential {} at {:?}",
        out.potential,
        out.positions
    );
    assert_eq!(out.follower_rates[0], Vector3::zeros());

    // The documented faults come first.
    let finite3 = |v: &Vector3<T>| all_finite(v);
    let expect = if input.followers.len() + 1 != n {
        Some(HitlFault::FollowerCount {
            expected: n - 1,
            got: input.followers.len(),
        })
    } else if !(finite3(&input.q_master) && finite3(&input.qd_master)) {
        Some(HitlFault::NonFiniteMaster)
    } else if input.master_age > p.max_age() {
        Some(HitlFault::MasterStale)
    } else {
        None
    };
    if expect.is_some() {
        assert_eq!(out.flags.fault, expect);
    }

    // The jump reference: a fresh reading moves it whenever the tick got
    // past the followers; a master-stage fault stops before them; others
    // may stop among them.
    let fresh = |r: &FollowerReading<T>| finite3(&r.q) && r.age <= p.max_age();
    let fk = |a: usize, r: &FollowerReading<T>| hitl.followers()[a].fk_jacobian(&r.q).0;
    let max2 = p.max_follower_step() * p.max_follower_step();
    let expected_jumps: Vec<Option<bool>> = input
        .followers
        .iter()
        .zip(prev.iter())
        .enumerate()
        .map(|(i, (r, pv))| match pv {
            _ if !fresh(r) => Some(false),
            Prev::None => Some(false),
            Prev::At(x) => Some((fk(i, r) - x).norm_squared() > max2),
            Prev::Unknown => None,
        })
        .collect();
    let past_followers = match out.flags.fault {
        None | Some(HitlFault::Law(_) | HitlFault::Impedance(_) | HitlFault::ReferenceOverflow) => {
            Some(true)
        }
        Some(
            HitlFault::FollowerCount { .. }
            | HitlFault::NonFiniteMaster
            | HitlFault::MasterStale
            | HitlFault::MasterFrozen
            | HitlFault::MasterJump,
        ) => Some(false),
        Some(_) => None,
    };
    if input.followers.len() == prev.len() {
        for (i, (r, pv)) in input.followers.iter().zip(prev.iter_mut()).enumerate() {
            match past_followers {
                Some(true) if fresh(r) => *pv = Prev::At(fk(i, r)),
                Some(true) | Some(false) => {}
                None => *pv = Prev::Unknown,
            }
        }
    }

    if let Some(f) = out.flags.fault {
        // A faulted tick has no output flag; the readings' flags only when
        // it got past the master.
        let fl = &out.flags;
        assert_eq!(
            (
                fl.speed_limited,
                fl.rate_limited,
                fl.damped,
                fl.collapsed_edges
            ),
            (0, 0, 0, 0),
            "{f:?}: {fl:?}"
        );
        assert!(fl.impedance.is_nominal(), "{f:?}: {fl:?}");
        if past_followers == Some(false) {
            assert_eq!(
                (fl.stale, fl.jumped, fl.rates_replaced),
                (0, 0, 0),
                "{f:?}: {fl:?}"
            );
        }
        assert_eq!(out.torque, Vector3::zeros(), "{f:?}");
        assert_eq!(out.force, Vector3::zeros(), "{f:?}");
        assert!(
            out.follower_rates.iter().all(|q| *q == Vector3::zeros()),
            "{f:?}: rates {:?}",
            out.follower_rates
        );
        return;
    }

    for (i, (arm, r)) in hitl.followers().iter().zip(input.followers).enumerate() {
        let a = i + 1;
        let stale = out.flags.stale & (1 << a) != 0;
        let jumped = out.flags.jumped & (1 << a) != 0;
        let bad = !finite3(&r.q) || r.age > p.max_age();
        assert_eq!(
            stale,
            bad || jumped,
            "follower {a}: stale flag {stale}, jumped {jumped}, reading {r:?}"
        );
        if let Some(want) = expected_jumps[i] {
            assert_eq!(jumped, want, "follower {a}: jump flag, reading {r:?}");
        }
        let qd = out.follower_rates[a];
        if stale {
            assert_eq!(qd, Vector3::zeros(), "stale follower {a} moves");
        }
        let lim = arm.limits().rate;
        for k in 0..3 {
            let (v, l) = (qd[k].as_f64().abs(), lim[k].as_f64());
            assert!(v <= l, "follower {a} joint {k}: rate {v} beyond {l}");
        }
    }
    if let Some(fmax) = hitl.impedance().force_limit() {
        let f = norm64(&out.force);
        let fm = fmax.as_f64();
        let eps = 8.0 * T::EPSILON.as_f64();
        let tiny = 8.0 * T::MIN_POSITIVE.as_f64() * T::EPSILON.as_f64();
        assert!(f <= fm * (1.0 + eps) + tiny, "|F| = {f} > {fm}");
    }
}
