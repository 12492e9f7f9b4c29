//! The stability certificate of sampled law (9), proved by simulation: the
//! library's own law, run on single integrators `x⁺ = x + T v⁺`
//! (`v⁺ = v + β(u − v)`), converges where the certificate says stable and
//! diverges where it says unstable, on a seeded sweep of formations (2D and
//! 3D, 3 to 6 agents, minimally and redundantly rigid), gains, periods,
//! cut-offs and lags over decades. Cases within 3% of the boundary (in the
//! gains or the period) are exempt, and so are those too slow to decide
//! (`|1 − ρ| < 10⁻³`).

use hitl_formation::formation::Formation;
use hitl_formation::formation::{
    DifferenceFilter, ExactSolver, FormationLaw, LawError, LawInput, Method, ModifiedLaw,
    ModifiedState, RateSource, SampledLoop,
};
use hitl_formation::graph::Graph;
use hitl_formation::math::Real;
use nalgebra::{SVector, Vector3};

mod common;
use common::Rng;

const N: usize = 6;
const E: usize = 12;

/// What the simulation saw.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Outcome {
    Converged,
    Diverged,
    Undecided,
}

/// The loop as the certificate models it, run with the library's law.
struct Run<'a, T: Real, const D: usize> {
    law: &'a ModifiedLaw<T, N, E>,
    period: T,
    beta: T,
}

impl<T: Real, const D: usize> Run<'_, T, D> {
    /// The largest `|e_k| / d_k²`.
    fn error(&self, x: &[SVector<T, D>]) -> f64 {
        let f = self.law.formation();
        let mut e = [T::zero(); E];
        f.errors(x, &mut e).unwrap();
        e.iter()
            .zip(f.distances_squared())
            .map(|(e, d2)| (e.as_f64() / d2.as_f64()).abs())
            .fold(0.0, f64::max)
    }

    /// From `x0`, until the error falls or grows `factor`-fold.
    fn outcome(&self, x0: &[SVector<T, D>], steps: usize, factor: f64) -> Outcome {
        let n = x0.len();
        let mut x = x0.to_vec();
        let mut v = vec![SVector::<T, D>::zeros(); n];
        let mut u = vec![SVector::<T, D>::zeros(); n];
        let mut st = ModifiedState::<T, D, N, E>::new();
        let e0 = self.error(&x);
        for _ in 0..steps {
            let input = LawInput::with_velocities(&x, &v);
            if self.law.compute(&mut st, input, &mut u).is_err() {
                return Outcome::Diverged;
            }
            for i in 0..n {
                let dv = (u[i] - v[i]) * self.beta;
                v[i] += dv;
                x[i] += v[i] * self.period;
            }
            let e = self.error(&x);
            if e.is_nan() || e >= factor * e0 {
                return Outcome::Diverged;
            }
            if e * factor < e0 {
                return Outcome::Converged;
            }
        }
        Outcome::Undecided
    }
}

/// A generated case.
#[derive(Clone, Debug)]
struct Case<const D: usize> {
    graph: Graph<N, E>,
    x_star: Vec<SVector<f64, D>>,
    delta: Vec<f64>,
    eta: Vec<f64>,
    period: f64,
    rate: RateSource<f64>,
    lag: f64,
}

/// Random positions of `n` agents in a box of side `s`, spread enough.
fn positions<const D: usize>(rng: &mut Rng, n: usize, s: f64) -> Vec<SVector<f64, D>> {
    loop {
        let x: Vec<SVector<f64, D>> = (0..n)
            .map(|_| SVector::from_fn(|_, _| rng.range(-s, s)))
            .collect();
        let min = (0..n)
            .flat_map(|i| (0..i).map(move |j| (i, j)))
            .map(|(i, j)| (x[i] - x[j]).norm())
            .fold(f64::INFINITY, f64::min);
        if min > 0.3 * s {
            return x;
        }
    }
}

/// A rigid graph in `D` dimensions: a strip (minimally rigid) or a
/// complete graph (redundantly rigid for 4 or more agents).
fn graph<const D: usize>(rng: &mut Rng) -> Graph<N, E> {
    let lo = if D == 2 { 3 } else { 4 };
    let n = lo + rng.below(N + 1 - lo);
    match (rng.below(3), D) {
        (0, _) if n <= 5 => Graph::complete(n).unwrap(),
        (_, 2) => Graph::triangulated_strip(n).unwrap(),
        _ => Graph::tetrahedral_strip(n).unwrap(),
    }
}

/// The largest eigenvalue of `M = 2RᵀR` at `x` (m²).
fn mu_max<const D: usize>(graph: &Graph<N, E>, x: &[SVector<f64, D>]) -> f64 {
    let n = D * x.len();
    let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
    for e in graph.edges() {
        let z = x[e.i] - x[e.j];
        for r in 0..D {
            for s in 0..D {
                let v = 2.0 * z[r] * z[s];
                m[(D * e.i + r, D * e.i + s)] += v;
                m[(D * e.j + r, D * e.j + s)] += v;
                m[(D * e.i + r, D * e.j + s)] -= v;
                m[(D * e.j + r, D * e.i + s)] -= v;
            }
        }
    }
    m.symmetric_eigenvalues().max()
}

/// A case whose `T δ μ_max` spans `[0.05, 4]` and `η μ_max` `[0.01, 30]`,
/// with periods `[10⁻⁴, 10⁻¹]` s,
/// `ω_c T` in `[0.05, 100]` or raw, sometimes a lag `τ/T` in `[0.3, 10]`,
/// sometimes per-edge gains.
fn case<const D: usize>(rng: &mut Rng) -> Case<D> {
    let graph = graph::<D>(rng);
    let n = graph.agent_count();
    let m = graph.edge_count();
    let scale = rng.decades(0.1, 10.0);
    let x_star = positions::<D>(rng, n, scale);
    let mu = mu_max(&graph, &x_star);
    let period = rng.decades(1e-4, 1e-1);
    let delta0 = rng.decades(0.05, 4.0) / (period * mu);
    let eta0 = rng.decades(0.01, 30.0) / mu;
    let per_edge = rng.below(3) == 0;
    let mut gains = |g0: f64| -> Vec<f64> {
        (0..m)
            .map(|_| {
                if per_edge {
                    g0 * rng.decades(0.3, 3.0)
                } else {
                    g0
                }
            })
            .collect()
    };
    let delta = gains(delta0);
    let eta = gains(eta0);
    let rate = match rng.below(6) {
        0 => RateSource::Measured,
        1 => RateSource::Exact(ExactSolver::try_new(1e-13, 500).unwrap()),
        2 => RateSource::Filtered(DifferenceFilter::raw(period).unwrap().allow_unstable()),
        _ => {
            let wc = rng.decades(0.05, 100.0) / period;
            let f = DifferenceFilter::try_new(period, wc).unwrap();
            RateSource::Filtered(f.allow_unstable())
        }
    };
    let lag = match (rng.below(3), rate) {
        (0, RateSource::Exact(_)) | (1 | 2, _) => 0.0,
        _ => period * rng.decades(0.3, 10.0),
    };
    Case {
        graph,
        x_star,
        delta,
        eta,
        period,
        rate,
        lag,
    }
}

impl<const D: usize> Case<D> {
    fn law(&self) -> ModifiedLaw<f64, N, E> {
        let f = Formation::from_reference(self.graph.clone(), &self.x_star).unwrap();
        ModifiedLaw::try_new(f, &self.delta, &self.eta, self.rate).unwrap()
    }

    fn sampled_loop(&self) -> SampledLoop<f64> {
        SampledLoop::try_new(self.period, self.rate)
            .unwrap()
            .with_actuator_lag(self.lag)
            .unwrap()
    }

    fn beta(&self) -> f64 {
        if self.lag > 0.0 {
            1.0 - (-self.period / self.lag).exp()
        } else {
            1.0
        }
    }

    /// The target perturbed by `10⁻⁶` of its scale.
    fn start(&self, rng: &mut Rng) -> Vec<SVector<f64, D>> {
        let s = self.x_star.iter().map(|p| p.norm()).fold(0.0, f64::max);
        self.x_star
            .iter()
            .map(|p| p + SVector::from_fn(|_, _| rng.range(-1e-6, 1e-6) * s))
            .collect()
    }
}

impl<const D: usize> Case<D> {
    /// The certificate with every gain scaled by `gain` and the period by
    /// `period` (a filter re-made at the new period with its cut-off).
    fn certify_scaled(&self, gain: f64, period: f64) -> bool {
        let mut c = self.clone();
        c.delta
            .iter_mut()
            .chain(c.eta.iter_mut())
            .for_each(|g| *g *= gain);
        c.period *= period;
        c.lag *= period;
        if let RateSource::Filtered(f) = c.rate {
            let remade = match f.cutoff() {
                Some(w) => DifferenceFilter::try_new(c.period, w),
                None => DifferenceFilter::raw(c.period),
            };
            c.rate = RateSource::Filtered(remade.unwrap().allow_unstable());
        }
        let law = c.law();
        law.certify_at(&c.sampled_loop(), &c.x_star).unwrap().stable
    }

    /// Within 3% of the boundary: moving every gain or the period by 3%
    /// changes the certificate's answer.
    fn near_boundary(&self, stable: bool) -> bool {
        [(0.97, 1.0), (1.03, 1.0), (1.0, 0.97), (1.0, 1.03)]
            .iter()
            .any(|&(g, p)| self.certify_scaled(g, p) != stable)
    }
}

/// Runs `count` cases in `D` dimensions; returns the cases that agreed
/// (stable, unstable) and the exempt ones (within 3% of the boundary, or
/// so slow, `|1 − ρ| < 10⁻³`, that deciding takes over `10⁴` steps).
fn sweep<const D: usize>(seed: u64, count: usize) -> ([usize; 2], usize) {
    let mut rng = Rng(seed);
    let (mut agreed, mut exempt) = ([0, 0], 0);
    for k in 0..count {
        let c = case::<D>(&mut rng);
        let law = c.law();
        let cert = law.certify_at(&c.sampled_loop(), &c.x_star).unwrap();
        let rho = cert.spectral_radius;
        let x0 = c.start(&mut rng);
        if (1.0 - rho).abs() < 1e-3 || c.near_boundary(cert.stable) {
            exempt += 1;
            continue;
        }
        // Enough steps for the slowest mode to decay or grow 10⁴-fold twice.
        let steps = (2.0 * 1e4f64.ln() / rho.ln().abs()).ceil() as usize + 100;
        let run = Run {
            law: &law,
            period: c.period,
            beta: c.beta(),
        };
        let seen = run.outcome(&x0, steps, 1e4);
        let want = if cert.stable {
            Outcome::Converged
        } else {
            Outcome::Diverged
        };
        assert_eq!(
            seen, want,
            "case {k} (seed {seed}): {c:?}, certificate {cert:?}"
        );
        agreed[usize::from(!cert.stable)] += 1;
    }
    (agreed, exempt)
}

#[test]
fn sweep_2d_agrees_with_simulation() {
    let (agreed, exempt) = sweep::<2>(0x2D, 250);
    eprintln!("2D: agreed (stable, unstable) {agreed:?}, exempt {exempt}");
    assert!(
        agreed[0] >= 60 && agreed[1] >= 60,
        "agreed {agreed:?}, exempt {exempt}"
    );
}

#[test]
fn sweep_3d_agrees_with_simulation() {
    let (agreed, exempt) = sweep::<3>(0x3D, 250);
    eprintln!("3D: agreed (stable, unstable) {agreed:?}, exempt {exempt}");
    assert!(
        agreed[0] >= 60 && agreed[1] >= 60,
        "agreed {agreed:?}, exempt {exempt}"
    );
}

/// The paper's triangle (sides 0.156, 0.156, 0.24 m).
fn paper_triangle<T: Real>() -> (Formation<T, N, E>, [Vector3<T>; 3]) {
    let f = T::of_f64;
    let x = [
        Vector3::new(f(0.2), f(0.0), f(0.2)),
        Vector3::new(f(0.3), f(-0.12), f(0.2)),
        Vector3::new(f(0.3), f(0.12), f(0.2)),
    ];
    let g = Graph::<N, E>::triangle().unwrap();
    (Formation::from_reference(g, &x).unwrap(), x)
}

fn paper_law<T: Real>(rate: RateSource<T>) -> Result<ModifiedLaw<T, N, E>, LawError> {
    let f = T::of_f64;
    ModifiedLaw::uniform(paper_triangle::<T>().0, f(200.0), f(60.0), rate)
}

fn filtered<T: Real>(period: f64, cutoff: Option<f64>) -> DifferenceFilter<T> {
    let f = T::of_f64;
    match cutoff {
        Some(w) => DifferenceFilter::try_new(f(period), f(w)).unwrap(),
        None => DifferenceFilter::raw(f(period)).unwrap(),
    }
}

/// The defect's cases: δ = 200, η = 60 on the paper triangle, ideal
/// integrators, no leader; the certificate, the construction check and
/// the simulation agree.
fn issue_cases<T: Real>() {
    let cases = [
        (1e-3, Some(50.0), true),
        (1e-3, Some(100.0), true),
        (1e-3, Some(200.0), false),
        (1e-3, Some(500.0), false),
        (1e-3, None, false),
        (4e-3, Some(50.0), false),
    ];
    let (_, x) = paper_triangle::<T>();
    for (period, cutoff, stable) in cases {
        let filt = filtered::<T>(period, cutoff);
        let law = paper_law(RateSource::Filtered(filt.allow_unstable())).unwrap();
        let cert = law.certify(T::of_f64(period)).unwrap();
        assert_eq!(
            cert.stable, stable,
            "T = {period}, cut-off {cutoff:?}: {cert:?}"
        );
        assert_eq!(cert.method, Method::Modal { modes: 3 });
        let at = law
            .certify_at(
                &SampledLoop::try_new(T::of_f64(period), law.rate()).unwrap(),
                &x,
            )
            .unwrap();
        assert_eq!(at.stable, stable);
        let rel = (at.spectral_radius.as_f64() / cert.spectral_radius.as_f64() - 1.0).abs();
        assert!(rel < 1e-4, "{at:?} vs {cert:?}");
        // Construction refuses exactly the unstable ones.
        match paper_law(RateSource::Filtered(filt)) {
            Ok(_) => assert!(stable),
            Err(LawError::Unstable { spectral_radius }) => {
                assert!(!stable);
                let want = cert.spectral_radius.as_f64();
                assert!((spectral_radius.get() - want).abs() <= 1e-6 * want);
            }
            Err(e) => panic!("{e}"),
        }
        // And the simulation says the same.
        let run = Run::<T, 3> {
            law: &law,
            period: T::of_f64(period),
            beta: T::one(),
        };
        let d = T::of_f64(1e-4);
        let x0 = [
            x[0] + Vector3::new(d, T::zero(), T::zero()),
            x[1],
            x[2] + Vector3::new(T::zero(), d, d),
        ];
        let want = if stable {
            Outcome::Converged
        } else {
            Outcome::Diverged
        };
        assert_eq!(
            run.outcome(&x0, 20_000, 1e2),
            want,
            "T = {period}, cut-off {cutoff:?}"
        );
    }
}

#[test]
fn issue_cases_f64() {
    issue_cases::<f64>();
}

#[test]
fn issue_cases_f32() {
    issue_cases::<f32>();
}

/// The largest stable `η`, cut-off and period of the paper's law agree with
/// the closed forms of `docs/design.md#the-sampled-law-9` (one mode decides:
/// `2 a η μ < (2 − a)(2 − T δ μ)` at `μ_max`), and each limit is a boundary:
/// stable 1% below it, unstable 1% above.
#[test]
fn stability_report_matches_the_closed_forms() {
    use hitl_formation::formation::StableLimit;
    let (_, x) = paper_triangle::<f64>();
    let (period, cutoff, delta, eta) = (1e-3, 50.0, 200.0, 60.0);
    let law = paper_law(RateSource::Filtered(filtered::<f64>(period, Some(cutoff)))).unwrap();
    let lp = SampledLoop::try_new(period, law.rate()).unwrap();
    let report = law.stability_report(&lp, &x).unwrap();
    assert!(report.certificate.stable && report.certificate.margin() > 0.0);
    let g = Graph::<N, E>::triangle().unwrap();
    let mu = mu_max(&g, &x);
    let a = filtered::<f64>(period, Some(cutoff)).alpha();
    let p = period * delta * mu;
    let eta_max = (2.0 - a) * (2.0 - p) / (2.0 * a * mu);
    let a_max = 2.0 * (2.0 - p) / (2.0 - p + 2.0 * eta * mu);
    let cutoff_max = a_max / (period * (1.0 - a_max));
    let limit = |l: StableLimit<f64>| match l {
        StableLimit::UpTo(v) => v,
        other => panic!("{other:?}"),
    };
    let got_eta = limit(report.max_eta);
    let got_cutoff = limit(report.max_cutoff.unwrap());
    assert!(
        (got_eta / eta_max - 1.0).abs() < 1e-6,
        "{got_eta} vs {eta_max}"
    );
    assert!(
        (got_cutoff / cutoff_max - 1.0).abs() < 1e-6,
        "{got_cutoff} vs {cutoff_max}"
    );
    // The period: a boundary of the certificate, the filter re-made there.
    let t_max = limit(report.max_period);
    eprintln!(
        "paper law: rho {:.6}, max eta {got_eta:.3} 1/m^2, max cut-off {got_cutoff:.2} rad/s, max period {t_max:.6} s",
        report.certificate.spectral_radius
    );
    let at = |t: f64| {
        let f = DifferenceFilter::try_new(t, cutoff)
            .unwrap()
            .allow_unstable();
        let l = SampledLoop::try_new(t, RateSource::Filtered(f)).unwrap();
        law.certify_at(&l, &x).unwrap().stable
    };
    assert!(at(0.99 * t_max) && !at(1.01 * t_max), "{t_max}");
    let with_eta = |h: f64| {
        let rate = RateSource::Filtered(filtered::<f64>(period, Some(cutoff)).allow_unstable());
        let l = ModifiedLaw::uniform(paper_triangle::<f64>().0, delta, h, rate).unwrap();
        l.certify_at(&lp, &x).unwrap().stable
    };
    assert!(with_eta(0.99 * got_eta) && !with_eta(1.01 * got_eta));
}
