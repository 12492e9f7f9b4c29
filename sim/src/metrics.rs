//! Error metrics: RMS and peak, per axis and in norm, over time windows;
//! the best-fitting rotation of a shape (Kabsch).

use nalgebra::{Matrix3, Rotation3, Vector3};

use hitl_formation::Real;

use crate::error::SimError;

/// Running RMS and peak of a stream of 3-vectors, per axis and in norm.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ErrorStats<T: Real> {
    count: u64,
    sum_sq: Vector3<T>,
    peak: Vector3<T>,
    peak_norm: T,
}

impl<T: Real> ErrorStats<T> {
    /// Adds one sample. A non-finite sample makes every statistic NaN
    /// from then on, so a blow-up cannot hide.
    pub fn push(&mut self, e: &Vector3<T>) {
        self.count += 1;
        for i in 0..3 {
            self.sum_sq[i] += e[i] * e[i];
            let a = e[i].abs();
            self.peak[i] = if a.finite() { self.peak[i].max(a) } else { a };
        }
        let n = e.norm();
        self.peak_norm = if n.finite() { self.peak_norm.max(n) } else { n };
    }

    /// Number of samples.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Per-axis RMS `sqrt(mean e_i²)` (zero with no samples).
    pub fn rms_axis(&self) -> Vector3<T> {
        if self.count == 0 {
            return Vector3::zeros();
        }
        let n = T::of_f64(self.count as f64);
        self.sum_sq.map(|s| (s / n).sqrt())
    }

    /// RMS of the norm, `sqrt(mean |e|²)`.
    pub fn rms(&self) -> T {
        if self.count == 0 {
            return T::zero();
        }
        (self.sum_sq.sum() / T::of_f64(self.count as f64)).sqrt()
    }

    /// Per-axis peak `max |e_i|`.
    pub fn peak_axis(&self) -> Vector3<T> {
        self.peak
    }

    /// Peak of the norm, `max |e|`.
    pub fn peak(&self) -> T {
        self.peak_norm
    }
}

/// [`ErrorStats`] over two time windows: a transient `[t0, t1)` and a steady
/// `[t1, t2]` (s). Samples outside both are ignored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowedStats<T: Real> {
    t0: T,
    t1: T,
    t2: T,
    /// Statistics over the transient window.
    pub transient: ErrorStats<T>,
    /// Statistics over the steady window.
    pub steady: ErrorStats<T>,
}

impl<T: Real> WindowedStats<T> {
    /// Windows `[t0, t1)` and `[t1, t2]` (s).
    ///
    /// # Errors
    /// [`SimError::NonFinite`] naming the first bound that is not finite,
    /// [`SimError::EmptyWindow`] unless `t0 < t1 < t2`.
    pub fn try_new(t0: T, t1: T, t2: T) -> Result<Self, SimError> {
        for (t, name) in [(t0, "t0"), (t1, "t1"), (t2, "t2")] {
            if !t.finite() {
                return Err(SimError::NonFinite(name));
            }
        }
        let empty = |name, start: T, end: T| SimError::EmptyWindow {
            name,
            start: start.as_f64(),
            end: end.as_f64(),
        };
        if t0 >= t1 {
            return Err(empty("transient", t0, t1));
        }
        if t1 >= t2 {
            return Err(empty("steady", t1, t2));
        }
        Ok(Self {
            t0,
            t1,
            t2,
            transient: ErrorStats::default(),
            steady: ErrorStats::default(),
        })
    }

    /// Adds the sample `e` taken at time `t`.
    pub fn push(&mut self, t: T, e: &Vector3<T>) {
        if t >= self.t0 && t < self.t1 {
            self.transient.push(e);
        } else if t >= self.t1 && t <= self.t2 {
            self.steady.push(e);
        }
    }
}

/// The rotation `R` that best maps the reference offsets onto the actual
/// ones in the least-squares sense, `min Σ |a_i − R r_i|²` over proper
/// rotations (Kabsch): with `H = Σ r_i a_iᵀ = U S Vᵀ`,
/// `R = V diag(1, 1, sign det(V Uᵀ)) Uᵀ`.
///
/// Offsets are taken about a pivot (for formation errors, the leader), so
/// the rotation is about that pivot. Returns the identity when the offsets
/// do not determine a rotation (fewer than two non-parallel offsets) or
/// contain non-finite values.
pub fn best_fit_rotation<T: Real>(reference: &[Vector3<T>], actual: &[Vector3<T>]) -> Rotation3<T> {
    let mut h = Matrix3::zeros();
    for (r, a) in reference.iter().zip(actual) {
        h += r * a.transpose();
    }
    if !h.iter().all(|v| v.finite()) || h.norm() == T::zero() {
        return Rotation3::identity();
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Rotation3::identity();
    };
    let v = v_t.transpose();
    let d = (v * u.transpose()).determinant();
    let mut s = Matrix3::identity();
    if d < T::zero() {
        s[(2, 2)] = -T::one();
    }
    let r = v * s * u.transpose();
    if r.iter().all(|x| x.finite()) {
        Rotation3::from_matrix_unchecked(r)
    } else {
        Rotation3::identity()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;

    #[test]
    fn stats() {
        let mut s = ErrorStats::<f64>::default();
        s.push(&Vector3::new(3.0, 0.0, 0.0));
        s.push(&Vector3::new(0.0, -4.0, 0.0));
        assert_eq!(s.count(), 2);
        assert_eq!(s.peak(), 4.0);
        assert_eq!(s.peak_axis(), Vector3::new(3.0, 4.0, 0.0));
        assert!((s.rms() - 12.5f64.sqrt()).abs() < 1e-12);
        s.push(&Vector3::new(f64::NAN, 0.0, 0.0));
        assert!(s.peak().is_nan() && s.rms().is_nan());
    }

    #[test]
    fn windows() {
        let mut w = WindowedStats::try_new(0.0f32, 1.0, 2.0).unwrap();
        w.push(0.5, &Vector3::new(1.0, 0.0, 0.0));
        w.push(1.5, &Vector3::new(0.0, 2.0, 0.0));
        w.push(3.0, &Vector3::new(9.0, 0.0, 0.0));
        assert_eq!(w.transient.peak(), 1.0);
        assert_eq!(w.steady.peak(), 2.0);
        assert_eq!(
            WindowedStats::try_new(1.0f32, 1.0, 2.0),
            Err(SimError::EmptyWindow {
                name: "transient",
                start: 1.0,
                end: 1.0
            })
        );
    }

    #[test]
    fn kabsch_recovers_rotation() {
        let rot =
            Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.2, -1.0, 0.4)), 0.9);
        let r = [Vector3::new(0.3, 0.1, 0.0), Vector3::new(-0.1, 0.25, 0.05)];
        let a = [rot * r[0], rot * r[1]];
        let fit = best_fit_rotation(&r, &a);
        for (ri, ai) in r.iter().zip(&a) {
            assert!((fit * ri - ai).norm() < 1e-12);
        }
        assert_eq!(best_fit_rotation::<f64>(&[], &[]), Rotation3::identity());
    }
}
