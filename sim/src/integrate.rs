//! Fixed-step integrators.

use core::ops::{Add, Mul};

use hitl_formation::Real;

/// One classical fourth-order Runge–Kutta step of `ẏ = f(t, y)` from `(t, y)`
/// over `h` seconds. `S` is any state that adds and scales, e.g. an
/// `nalgebra::SVector`.
pub fn rk4_step<T, S, F>(f: F, t: T, y: S, h: T) -> S
where
    T: Real,
    S: Copy + Add<Output = S> + Mul<T, Output = S>,
    F: Fn(T, S) -> S,
{
    let c = T::of_f64;
    let half = h * c(0.5);
    let k1 = f(t, y);
    let k2 = f(t + half, y + k1 * half);
    let k3 = f(t + half, y + k2 * half);
    let k4 = f(t + h, y + k3 * h);
    y + (k1 + k2 * c(2.0) + k3 * c(2.0) + k4) * (h / c(6.0))
}

/// One semi-implicit (symplectic) Euler step of the second-order system
/// `p̈ = a(t, p, ṗ)`: `v⁺ = v + h·a(t, p, v)`, `p⁺ = p + h·v⁺`. Returns
/// `(p⁺, v⁺)`. Energy-stable for oscillators where explicit Euler gains
/// energy.
pub fn semi_implicit_euler_step<T, S, F>(a: F, t: T, p: S, v: S, h: T) -> (S, S)
where
    T: Real,
    S: Copy + Add<Output = S> + Mul<T, Output = S>,
    F: Fn(T, S, S) -> S,
{
    let v1 = v + a(t, p, v) * h;
    (p + v1 * h, v1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn rk4_is_fourth_order() {
        // ẏ = −y, y(0) = 1: global error at t = 1 falls ~16× per halving.
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let mut y = Vector2::new(1.0, 0.0);
            for i in 0..n {
                y = rk4_step(|_, y: Vector2<f64>| -y, i as f64 * h, y, h);
            }
            (y.x - (-1.0f64).exp()).abs()
        };
        let ratio = err(10) / err(20);
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn symplectic_euler_keeps_oscillator_bounded() {
        let (mut p, mut v) = (1.0f64, 0.0f64);
        for i in 0..100_000 {
            (p, v) = semi_implicit_euler_step(|_, p: f64, _| -p, i as f64 * 0.01, p, v, 0.01);
        }
        let energy = 0.5 * (p * p + v * v);
        assert!((energy - 0.5).abs() < 0.01, "energy {energy}");
    }
}
