//! What a tick reports beside its commands: the flags, and the actual
//! formation's distance errors and potential `V`.

use nalgebra::Vector3;

use crate::formation::Formation;
use crate::impedance::Status;
use crate::math::{Real, sqrt};

use super::HitlFault;

/// What a tick flags beside its outputs.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct HitlFlags {
    /// `Some` when the tick gave the safe output. The flags of the outputs
    /// ([`speed_limited`](Self::speed_limited),
    /// [`rate_limited`](Self::rate_limited), [`damped`](Self::damped),
    /// [`collapsed_edges`](Self::collapsed_edges),
    /// [`impedance`](Self::impedance)) are then clear: a faulted tick has
    /// only the safe outputs. The flags of the readings
    /// ([`stale`](Self::stale), [`jumped`](Self::jumped),
    /// [`rates_replaced`](Self::rates_replaced)) say what the tick found of
    /// the follower readings before it stopped (nothing, all zero, if it
    /// stopped at the master or at a follower).
    pub fault: Option<HitlFault>,
    /// Bit `i`: agent `i`'s reading (the follower at
    /// `HitlInput::followers[i − 1]`) was not used — stale, non-finite, or
    /// a jump (then [`jumped`](Self::jumped) has bit `i` too) — so the
    /// follower holds: zero joint rate, its last used position in the law.
    /// Bit 0 (the master) is never set: a bad master reading is a fault.
    pub stale: u64,
    /// Bit `i`: agent `i`'s end-effector moved more than
    /// [`HitlParams::max_follower_step`](super::HitlParams::max_follower_step)
    /// since its previous fresh reading (used or not; none before the
    /// first), so this reading was not used. A one-tick outlier holds the
    /// follower for two ticks (the outlier, then the step back from it) and
    /// changes nothing else; a lasting step is taken on the tick after it —
    /// so is an outlier that repeats for two ticks or more, which the
    /// follower then follows.
    pub jumped: u64,
    /// Bit `i`: agent `i`'s measured joint rates
    /// ([`FollowerReading::qd`](super::FollowerReading::qd)) were NaN or
    /// infinite; its velocity estimate used its last command instead.
    pub rates_replaced: u64,
    /// Bit `i`: agent `i`'s task velocity was scaled to the speed limit.
    pub speed_limited: u64,
    /// Bit `i`: agent `i`'s joint rates were scaled to the rate limits.
    pub rate_limited: u64,
    /// Bit `i`: agent `i` was near a singularity (damped resolved rate).
    pub damped: u64,
    /// Edges of nearly coincident agents in the follower law.
    pub collapsed_edges: usize,
    /// The impedance law's limits and faults.
    pub impedance: Status,
}

impl HitlFlags {
    /// `true` when nothing was flagged at all.
    pub fn is_nominal(&self) -> bool {
        self.fault.is_none()
            && self.stale == 0
            && self.jumped == 0
            && self.rates_replaced == 0
            && self.speed_limited == 0
            && self.rate_limited == 0
            && self.damped == 0
            && self.collapsed_edges == 0
            && self.impedance.is_nominal()
    }
}

/// Writes the distance errors `|z_k| − d_k` (m) of the formation at
/// `positions` into `errors` (entries beyond the edge count zero) and
/// returns its potential `V = ¼ Σ_k (|z_k|² − d_k²)²` (m⁴, eq. 8). `V`
/// grows as length⁴ and leaves the type's range for formations whose law
/// output (length³) is still finite: both saturate at the type's largest
/// finite value.
pub(super) fn formation_errors<T: Real, const N: usize, const E: usize>(
    shape: &Formation<T, N, E>,
    positions: &[Vector3<T>; N],
    errors: &mut [T; E],
) -> T {
    let max = T::max_value().unwrap_or(T::one());
    let saturate = |x: T| if x.finite() { x } else { max };
    let mut edges = shape
        .graph()
        .edges()
        .iter()
        .zip(shape.distances().iter().zip(shape.distances_squared()));
    let mut v = T::zero();
    for error in errors.iter_mut() {
        *error = T::zero();
        let Some((edge, (&d, &d2))) = edges.next() else {
            continue;
        };
        // Both ends exist: the edges come from the validated graph.
        let (Some(xi), Some(xj)) = (positions.get(edge.i), positions.get(edge.j)) else {
            continue;
        };
        let z2 = (xi - xj).norm_squared();
        *error = saturate(sqrt(z2) - d);
        let e = z2 - d2;
        v += e * e;
    }
    saturate(v * T::of_f64(0.25))
}
