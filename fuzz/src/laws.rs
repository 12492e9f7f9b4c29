//! Formation laws (6) and (9) on arbitrary positions, velocities and gains.
//!
//! Invariants: no panic; a successful call writes only finite outputs and a
//! finite report; a failed call leaves `u[..n]` zeroed (when `u` holds `n`
//! entries); a non-finite input that the call reads is an error, never a
//! success; velocity saturation keeps `|u_i| ≤ v_max` and the direction;
//! the per-robot controller's output is always finite and its masks are
//! consistent.

use hitl_formation::formation::{
    AgentController, AgentRate, AgentState, DifferenceFilter, ExactSolver, FormationLaw,
    GradientLaw, LawError, LawInput, LawReport, ModifiedLaw, ModifiedState, NeighbourGains,
    NeighbourReading, RateSource, VelocityLimit,
};
use hitl_formation::framework::FrameworkError;
use hitl_formation::{Real, formation::Formation, graph::Graph};
use nalgebra::SVector;

use crate::bytes::{Bytes, is_f32, norm64};

const N: usize = 6;
const E: usize = 12;
const K: usize = 6;

/// The harness.
pub fn run(data: &[u8]) {
    let mut b = Bytes::new(data);
    match (b.bool(), b.bool()) {
        (false, false) => run_typed::<f32, 2>(&mut b),
        (false, true) => run_typed::<f32, 3>(&mut b),
        (true, false) => run_typed::<f64, 2>(&mut b),
        (true, true) => run_typed::<f64, 3>(&mut b),
    }
}

fn graph(b: &mut Bytes) -> Option<Graph<N, E>> {
    let n = 2 + b.below(N - 1);
    match b.below(6) {
        0 => Graph::triangle().ok(),
        1 => Graph::square_with_diagonal().ok(),
        2 => Graph::triangulated_strip(n).ok(),
        3 => Graph::tetrahedral_strip(n).ok(),
        4 => Graph::cycle(n).ok(),
        _ => {
            let mut g = Graph::new(n).ok()?;
            for _ in 0..b.below(E + 1) {
                let _ = g.add_edge(b.below(n), b.below(n));
            }
            Some(g)
        }
    }
}

fn run_typed<T: Real, const D: usize>(b: &mut Bytes) {
    let Some(g) = graph(b) else { return };
    let n = g.agent_count();
    let m = g.edge_count();
    let d: Vec<T> = (0..m)
        .map(|_| {
            if b.below(8) == 0 {
                b.real()
            } else {
                b.positive(3.0)
            }
        })
        .collect();
    let Ok(f) = Formation::<T, N, E>::from_distances(g, &d) else {
        return;
    };
    let delta: Vec<T> = (0..m).map(|_| gain(b)).collect();
    let eta: Vec<T> = (0..m).map(|_| gain(b)).collect();
    let leaders: Vec<usize> = (0..b.below(3)).map(|_| b.below(n + 1)).collect();
    let rate = match b.below(3) {
        0 => RateSource::Measured,
        1 => match DifferenceFilter::try_new(b.real(), b.real()) {
            Ok(fl) => RateSource::Filtered(fl),
            Err(e) => {
                assert!(matches!(e, LawError::InvalidParameter { .. }));
                match DifferenceFilter::raw(b.positive(0.1)) {
                    Ok(fl) => RateSource::Filtered(fl),
                    Err(e) => panic!("raw filter with a positive period failed: {e:?}"),
                }
            }
        },
        _ => {
            let iters = b.below(40);
            match ExactSolver::try_new(b.real(), iters) {
                Ok(s) => RateSource::Exact(s),
                Err(_) => RateSource::Exact(ExactSolver::default()),
            }
        }
    };
    let uniform = b.bool();
    let grad = if uniform {
        GradientLaw::uniform(f.clone(), delta.first().copied().unwrap_or(T::one()))
    } else {
        GradientLaw::try_new(f.clone(), &delta)
    };
    let modi = if uniform {
        ModifiedLaw::uniform(
            f.clone(),
            delta.first().copied().unwrap_or(T::one()),
            eta.first().copied().unwrap_or(T::zero()),
            rate,
        )
    } else {
        ModifiedLaw::try_new(f.clone(), &delta, &eta, rate)
    };
    // Gain errors exactly when a gain is bad.
    let bad_delta = |v: &T| !v.finite() || *v <= T::zero();
    let bad_eta = |v: &T| !v.finite() || *v < T::zero();
    let (dd, ee) = if uniform {
        (&delta[..delta.len().min(1)], &eta[..eta.len().min(1)])
    } else {
        (&delta[..], &eta[..])
    };
    let delta_bad = dd.iter().any(bad_delta);
    let eta_bad = ee.iter().any(bad_eta);
    // A gain error exactly when a gain is bad; with good gains a law may
    // still be refused, for a flexible shape or an unstable sampled loop.
    let gain_error = |e: Option<&LawError>| {
        matches!(
            e,
            Some(LawError::InvalidGain { .. } | LawError::GainCount { .. })
        )
    };
    assert_eq!(
        gain_error(grad.as_ref().err()),
        delta_bad,
        "{grad:?} for delta {dd:?}"
    );
    assert_eq!(
        gain_error(modi.as_ref().err()),
        delta_bad || eta_bad,
        "{modi:?}"
    );
    for e in [grad.as_ref().err(), modi.as_ref().err()]
        .into_iter()
        .flatten()
    {
        assert!(
            gain_error(Some(e)) || matches!(e, LawError::Flexible | LawError::Unstable { .. }),
            "{e:?}"
        );
    }
    let lim = VelocityLimit::try_new(b.real::<T>()).ok();
    let ticks = 1 + b.below(4);
    if let Ok(law) = grad {
        let law = law
            .with_leaders(&leaders)
            .unwrap_or_else(|_| law_nl(&f, &delta, uniform));
        let mut st = ();
        drive::<T, D, _>(b, &law, &mut st, ticks, lim.as_ref());
        agents::<T, D>(b, &law, None, n);
    }
    if let Ok(law) = modi {
        let law = match law.clone().with_leaders(&leaders) {
            Ok(l) => l,
            Err(e) => {
                assert!(matches!(
                    e,
                    LawError::LeaderOutOfRange { .. } | LawError::DuplicateLeader { .. }
                ));
                law
            }
        };
        let mut st = ModifiedState::<T, D, N, E>::new();
        drive(b, &law, &mut st, ticks, lim.as_ref());
        agents::<T, D>(b, law.gradient(), Some(&law), n);
    }
}

fn law_nl<T: Real>(f: &Formation<T, N, E>, delta: &[T], uniform: bool) -> GradientLaw<T, N, E> {
    let r = if uniform {
        GradientLaw::uniform(f.clone(), delta.first().copied().unwrap_or(T::one()))
    } else {
        GradientLaw::try_new(f.clone(), delta)
    };
    r.expect("built once already")
}

fn gain<T: Real>(b: &mut Bytes) -> T {
    if b.below(8) == 0 {
        b.real()
    } else {
        b.positive(5.0)
    }
}

fn positions<T: Real, const D: usize>(b: &mut Bytes, n: usize) -> Vec<SVector<T, D>> {
    let count = match b.below(16) {
        0 => n.saturating_sub(1),
        1 => n + 1,
        _ => n,
    };
    let mut x: Vec<SVector<T, D>> = Vec::with_capacity(count);
    for i in 0..count {
        let p = if i > 0 && b.below(6) == 0 {
            // Coincident with an earlier agent.
            x[b.below(i)]
        } else {
            b.vector_moderate::<T, D>()
        };
        x.push(p);
    }
    x
}

fn finite_slice<T: Real, const D: usize>(v: &[SVector<T, D>]) -> bool {
    v.iter().all(|p| p.iter().all(|c| c.finite()))
}

fn check_report<T: Real>(rep: &LawReport<T>, m: usize) {
    assert!(rep.collapsed_edges <= m);
    assert_eq!(rep.collapsed_edges == 0, rep.first_collapsed.is_none());
    if let Some(s) = rep.solver {
        assert!(
            s.relative_residual.finite() && s.relative_residual >= T::zero(),
            "solver report {s:?}"
        );
    }
}

fn drive<T: Real, const D: usize, L: FormationLaw<T, D>>(
    b: &mut Bytes,
    law: &L,
    st: &mut L::State,
    ticks: usize,
    lim: Option<&VelocityLimit<T>>,
) {
    let n = law.agent_count();
    for _ in 0..ticks {
        let x = positions::<T, D>(b, n);
        let v = positions::<T, D>(b, n);
        let with_v = b.below(8) != 0;
        let input = if with_v {
            LawInput::with_velocities(&x, &v)
        } else {
            LawInput::positions(&x)
        };
        let ulen = if b.below(16) == 0 {
            n.saturating_sub(1)
        } else {
            n + b.below(2)
        };
        // Garbage in the output buffer: the law must overwrite or zero it.
        let mut u = vec![SVector::<T, D>::repeat(T::of_f64(f64::NAN)); ulen];
        let r = law.compute(st, input, &mut u);
        match r {
            Ok(rep) => {
                assert!(ulen >= n && x.len() == n);
                assert!(finite_slice(&x), "Ok with non-finite positions");
                assert!(finite_slice(&u[..n]), "non-finite output {:?}", &u[..n]);
                check_report(&rep, usize::MAX);
                if let Some(lim) = lim {
                    saturate(lim, &mut u[..n], |i| !law.is_leader(i));
                }
            }
            Err(e) => {
                if ulen >= n {
                    assert!(
                        u[..n].iter().all(|p| p.iter().all(|c| *c == T::zero())),
                        "output not zeroed on {e:?}"
                    );
                } else {
                    assert!(
                        matches!(
                            e,
                            LawError::Framework(FrameworkError::BufferTooSmall { .. })
                        ),
                        "{e:?}"
                    );
                }
                if ulen >= n && x.len() == n && finite_slice(&x) {
                    // Then the error is about velocities or overflow.
                    assert!(
                        matches!(
                            e,
                            LawError::MissingVelocities
                                | LawError::VelocityCount { .. }
                                | LawError::NonFiniteVelocity { .. }
                                | LawError::NonFiniteOutput { .. }
                        ),
                        "{e:?} with finite positions"
                    );
                    if let LawError::NonFiniteVelocity { agent } = e {
                        assert!(!v[agent].iter().all(|c| c.finite()));
                    }
                }
            }
        }
        // Saturation of arbitrary vectors too.
        if let Some(lim) = lim {
            let mut w: Vec<SVector<T, D>> = (0..n).map(|_| b.vector::<T, D>()).collect();
            saturate(lim, &mut w, |_| true);
        }
    }
}

fn saturate<T: Real, const D: usize>(
    lim: &VelocityLimit<T>,
    u: &mut [SVector<T, D>],
    sel: impl Fn(usize) -> bool + Copy,
) {
    let before: Vec<SVector<T, D>> = u.to_vec();
    let mut flags = vec![true; u.len()];
    let rep = lim
        .apply_where(u, Some(&mut flags), sel)
        .expect("flags long enough");
    let vmax = lim.v_max().as_f64();
    let eps = T::EPSILON.as_f64() * 8.0;
    let mut count = 0;
    for (i, (a, o)) in u.iter().zip(&before).enumerate() {
        if !sel(i) {
            assert_eq!(a, o, "unselected agent {i} changed");
            assert!(!flags[i]);
            continue;
        }
        let na = norm64(a);
        if flags[i] {
            count += 1;
        } else {
            assert_eq!(a, o, "unflagged agent {i} changed");
        }
        if o.iter().all(|c| c.finite()) {
            assert!(
                a.iter().all(|c| c.finite()),
                "saturation made {o} non-finite"
            );
            assert!(
                na <= vmax * (1.0 + eps),
                "|u| = {na} > v_max = {vmax} (from {o})"
            );
            // Direction kept: a = s o with s in [0, 1].
            let no = norm64(o);
            if flags[i] && no > 0.0 {
                // Compare with o's unit direction times |a|, computed
                // through o / max|o_i| (|o| itself may overflow f64 here).
                let mo = o.iter().fold(0.0f64, |m, c| m.max(c.as_f64().abs()));
                let so: Vec<f64> = o.iter().map(|c| c.as_f64() / mo).collect();
                let ns = so.iter().map(|c| c * c).sum::<f64>().sqrt();
                for (ac, sc) in a.iter().zip(&so) {
                    let want = sc / ns * na;
                    let err = (ac.as_f64() - want).abs();
                    assert!(
                        err <= eps * 4.0 * vmax + f64::from(f32::MIN_POSITIVE),
                        "direction changed: {o} -> {a}"
                    );
                }
            }
        } else {
            // A non-finite vector becomes zero and is counted.
            assert!(flags[i] && a.iter().all(|c| *c == T::zero()));
        }
    }
    assert_eq!(rep.count, count);
    let bad = lim.apply(u, Some(&mut flags[..u.len().saturating_sub(1)]));
    assert!(u.is_empty() || bad.is_err());
}

/// Per-robot controllers for every agent, fed readings derived from
/// arbitrary positions with arbitrary ages, missing entries and garbage.
fn agents<T: Real, const D: usize>(
    b: &mut Bytes,
    grad: &GradientLaw<T, N, E>,
    modi: Option<&ModifiedLaw<T, N, E>>,
    n: usize,
) {
    let max_age: T = if b.bool() { b.real() } else { T::of_f64(0.05) };
    for agent in 0..=n {
        let ctl = match modi {
            None => AgentController::<T, K>::from_gradient(grad, agent, max_age),
            Some(l) => AgentController::<T, K>::from_modified(l, agent, max_age),
        };
        let ctl = match ctl {
            Ok(c) => c,
            Err(e) => {
                let ok = matches!(
                    e,
                    LawError::AgentOutOfRange { .. }
                        | LawError::NeighbourCapacity { .. }
                        | LawError::InvalidParameter { .. }
                        | LawError::CentralisedRate
                );
                assert!(ok, "{e:?}");
                if agent < n && max_age.finite() && max_age >= T::zero() {
                    assert!(
                        !matches!(e, LawError::AgentOutOfRange { .. }),
                        "{e:?} for agent {agent} < {n}"
                    );
                }
                continue;
            }
        };
        tick_agent::<T, D>(b, &ctl);
    }
    // A controller from raw, arbitrary slot parameters: a slot is accepted
    // only with a finite positive distance and valid gains.
    let raw: Vec<(T, T, T)> = (0..b.below(K + 2))
        .map(|_| (b.real(), b.real(), b.real()))
        .collect();
    let mut slots: Vec<NeighbourGains<T>> = Vec::new();
    for (s, &(distance, delta, eta)) in raw.iter().enumerate() {
        let d2 = distance * distance;
        let valid = distance.finite()
            && distance > T::zero()
            && d2.finite()
            && d2 > T::zero()
            && delta.finite()
            && delta > T::zero()
            && eta.finite()
            && eta >= T::zero();
        match NeighbourGains::try_new(s, s, distance, delta, eta) {
            Ok(nb) => {
                assert!(valid, "slot {s} accepted: {distance:?} {delta:?} {eta:?}");
                slots.push(nb);
            }
            Err(e) => assert!(!valid, "slot {s} refused: {e:?}"),
        }
    }
    let rate = match b.below(3) {
        0 => AgentRate::Proportional,
        1 => AgentRate::Measured,
        _ => match DifferenceFilter::try_new(b.positive(0.1), b.positive(1000.0)) {
            Ok(f) => AgentRate::Filtered(f),
            Err(e) => panic!("valid filter refused: {e:?}"),
        },
    };
    match AgentController::<T, K>::try_new(&slots, rate, max_age) {
        Ok(ctl) => {
            for s in &slots {
                assert!(s.distance().finite() && s.distance() > T::zero());
                assert!(s.delta().finite() && s.delta() > T::zero());
                assert!(s.eta().finite() && s.eta() >= T::zero());
            }
            tick_agent::<T, D>(b, &ctl);
        }
        Err(e) => assert!(!matches!(e, LawError::AgentOutOfRange { .. })),
    }
}

fn tick_agent<T: Real, const D: usize>(b: &mut Bytes, ctl: &AgentController<T, K>) {
    let k = ctl.neighbour_count();
    let mut st = AgentState::<T, K>::new();
    for _ in 0..1 + b.below(4) {
        let count = if b.below(16) == 0 { k + 1 } else { k };
        let readings: Vec<Option<NeighbourReading<T, D>>> = (0..count)
            .map(|_| {
                if b.below(8) == 0 {
                    None
                } else {
                    Some(NeighbourReading {
                        offset: b.vector_moderate(),
                        velocity: if b.bool() {
                            Some(b.vector_moderate())
                        } else {
                            None
                        },
                        age: if b.bool() { b.real() } else { T::zero() },
                    })
                }
            })
            .collect();
        match ctl.compute(&mut st, &readings) {
            Ok(out) => {
                assert_eq!(count, k);
                assert!(out.u.iter().all(|c| c.finite()), "agent output {}", out.u);
                let all = if k == 64 { u64::MAX } else { (1u64 << k) - 1 };
                assert_eq!(out.dropped & !all, 0);
                assert_eq!(out.rejected & !out.dropped, 0);
                assert_eq!(out.collapsed & out.dropped, 0);
                assert_eq!(out.used + out.dropped.count_ones() as usize, k);
                for (s, r) in readings.iter().enumerate() {
                    let bit = 1u64 << s;
                    let fresh_finite = match r {
                        None => false,
                        Some(r) => r.age >= T::zero() && r.offset.iter().all(|c| c.finite()),
                    };
                    if !fresh_finite {
                        assert!(out.dropped & bit != 0, "slot {s} used: {r:?}");
                    }
                }
                if out.overflow {
                    assert!(out.u.iter().all(|c| *c == T::zero()));
                }
            }
            Err(e) => {
                assert_eq!(
                    e,
                    LawError::ReadingCount {
                        expected: k,
                        got: count
                    }
                );
            }
        }
    }
    let _ = is_f32::<T>();
}
