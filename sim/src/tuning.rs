//! The fair comparison of laws (6) and (9)
//! (`docs/design.md#the-fair-comparison`): each law at its best gains from a
//! grid, under the same constraint, the stability margin `1 − ρ` of the
//! linearised sampled loop (the library's certificate, with the followers'
//! actuator lag) and the scenario's rate limits.
//!
//! Law (6) is law (9) with `η = 0`, so one certificate covers both: per mode
//! `μ` of `G`, the loop `e⁺ = e + T ζ⁺`, `ζ⁺ = (1 − β) ζ + β ν` with
//! `ν = −μ (δ e + η ė̂)` and `β = 1 − e^{−T/τ_a}`.

use hitl_formation::formation::LawError;
use hitl_formation::formation::{DifferenceFilter, ModifiedLaw, RateSource, SampledLoop};
use hitl_formation::{Error, Real};

use crate::{LawKind, PaperScenario, SimError, Summary};

/// The grid of `δ` (1/(m²·s)) the fair comparison searches, for both laws.
pub const FAIR_DELTAS: [f64; 6] = [100.0, 200.0, 400.0, 800.0, 1600.0, 3200.0];

/// The grid of `η` (1/m²) the fair comparison searches for law (9).
pub const FAIR_ETAS: [f64; 4] = [15.0, 30.0, 60.0, 120.0];

/// The points of the fair comparison, named: the documented scenario
/// (`PaperScenario::paper`, law (9), no feedback), then one parameter moved
/// (the leader's amplitude and frequency, the followers' joint-rate limit),
/// then a slow leader (a quarter of the frequencies, run 40 s), whose
/// periodic window is one period of its motion, `4 · 2π/1.5` s.
pub fn fair_sweep<T: Real>() -> [(&'static str, PaperScenario<T>); 7] {
    let f = T::of_f64;
    let base = PaperScenario::<T>::paper(LawKind::Modified, false);
    let (mut a15, mut a2, mut w15, mut w2, mut r) = (base, base, base, base, base);
    a15.amplitude *= f(1.5);
    a2.amplitude *= f(2.0);
    w15.omega *= f(1.5);
    w2.omega *= f(2.0);
    r.config.joint_rate_limit = f(0.25);
    let mut slow = base;
    slow.omega *= f(0.25);
    slow.periodic_window *= f(2.0);
    slow.duration = f(40.0);
    [
        ("nominal", base),
        ("amplitude x1.5", a15),
        ("amplitude x2", a2),
        ("frequency x1.5", w15),
        ("frequency x2", w2),
        ("rate limit 0.25 rad/s", r),
        ("frequency x0.25", slow),
    ]
}

/// The gains of one law and what the grid search found for them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuned<T: Real> {
    /// The scenario at these gains (its `config.delta`, `config.eta`).
    pub scenario: PaperScenario<T>,
    /// The stability margin `1 − ρ` of its sampled loop (per tick).
    pub margin: T,
    /// The score the search minimised (the caller's measure).
    pub score: T,
}

impl<T: Real> PaperScenario<T> {
    /// The stability margin `1 − ρ` of the scenario's sampled loop (per
    /// tick): the followers' law linearised at the prescribed shape, with
    /// its period, its `ė` filter and the followers' actuator lag, the
    /// leader held still. Law (6) is certified as law (9) with `η = 0`.
    /// Negative when the loop is unstable.
    ///
    /// # Errors
    /// [`SimError::Setup`] when the library refuses the law or the loop.
    pub fn loop_margin(&self) -> Result<T, SimError> {
        let mut c = self.config;
        if self.law == LawKind::Gradient {
            c.eta = T::zero();
        }
        // The filter opts out of the library's own refusal of an unstable
        // law, so that the certificate can measure how unstable it is.
        let shape = c.shape()?;
        let law = DifferenceFilter::try_new(c.period, c.rate_cutoff)
            .map(|f| RateSource::Filtered(f.allow_unstable()))
            .and_then(|rate| ModifiedLaw::uniform(shape, c.delta, c.eta, rate))
            .and_then(|l| l.with_leaders(&[0]))
            .map_err(hitl_formation::Error::from)?;
        let cert = SampledLoop::try_new(c.period, law.rate())
            .and_then(|lp| lp.with_actuator_lag(self.actuator_lag))
            .and_then(|lp| law.certify_loop(&lp))
            .map_err(hitl_formation::Error::from)?;
        Ok(cert.margin())
    }

    /// The best gains of the scenario's law on the grid `deltas` × `etas`
    /// (`etas` ignored for law (6)), among those whose loop margin is at
    /// least `min_margin`, that the library accepts and whose run has no
    /// fault: the lowest
    /// `score(summary)`. `None` when no point of the grid qualifies.
    ///
    /// # Errors
    /// As [`loop_margin`](Self::loop_margin) and [`run`](Self::run).
    pub fn tune(
        &self,
        deltas: &[T],
        etas: &[T],
        min_margin: T,
        score: impl Fn(&Summary<T>) -> T,
    ) -> Result<Option<Tuned<T>>, SimError> {
        let zero = [T::zero()];
        let etas = if self.law == LawKind::Gradient {
            &zero[..]
        } else {
            etas
        };
        let mut best: Option<Tuned<T>> = None;
        for &delta in deltas {
            for &eta in etas {
                let mut sc = *self;
                sc.config.delta = delta;
                sc.config.eta = eta;
                let margin = sc.loop_margin()?;
                if margin < min_margin {
                    continue;
                }
                // The library refuses a law whose loop is unstable without
                // the lag, at the filter's own period: not a candidate.
                let s = match sc.run(|_| {}) {
                    Err(SimError::Setup(Error::Law(LawError::Unstable { .. }))) => continue,
                    r => r?,
                };
                let v = score(&s);
                if s.faults == 0 && v.finite() && best.is_none_or(|b| v < b.score) {
                    best = Some(Tuned {
                        scenario: sc,
                        margin,
                        score: v,
                    });
                }
            }
        }
        Ok(best)
    }

    /// The common constraint of the fair comparison: the loop margin of
    /// the documented law (9) gains (`δ = 200`, `η = 60`) at this point.
    ///
    /// # Errors
    /// As [`loop_margin`](Self::loop_margin).
    pub fn fair_margin(&self) -> Result<T, SimError> {
        let mut sc = *self;
        sc.law = LawKind::Modified;
        let paper = hitl_workloads::PaperConfig::<T>::paper();
        sc.config.delta = paper.delta;
        sc.config.eta = paper.eta;
        sc.loop_margin()
    }

    /// [`tune`](Self::tune) on [`FAIR_DELTAS`] × [`FAIR_ETAS`] with
    /// [`fair_margin`](Self::fair_margin), scoring the followers' whole-run
    /// RMS shape error (the shape placed at the leader with the
    /// best-fitting rotation): what a distance-based law controls, which
    /// the error by translation mixes with the formation's free rotation.
    ///
    /// # Errors
    /// As [`tune`](Self::tune); [`SimError::NoCandidate`] when no gain of
    /// the grid qualifies.
    pub fn tune_fairly(&self) -> Result<Tuned<T>, SimError> {
        let deltas = FAIR_DELTAS.map(T::of_f64);
        let etas = FAIR_ETAS.map(T::of_f64);
        self.tune(&deltas, &etas, self.fair_margin()?, |s| {
            s.worst_rotated(|w| w.whole.rms())
        })?
        .ok_or(SimError::NoCandidate)
    }
}
