//! Impedance law (13) for haptic feedback on the master robot (paper §III,
//! eqs. 12–14, Fig. 3), discretised, saturated, passivity-checked and
//! mapped to joint torques.
//!
//! # The law
//!
//! The paper renders the end-effector impedance (12)–(13)
//!
//! ```text
//! F_d(s) = (M_d s² + D_d s + K_d) x(s) = (M_d s + D_d + K_d/s) ẋ(s),   ẋ = dx/dt (14)
//! ```
//!
//! In the human-in-the-loop coupling the input is the error
//! `e = x_m − x_h` (m) between the master reference `x_m` given by the
//! formation and the human's hand position `x_h`, so the device renders
//!
//! ```text
//! F = M ë + D ė + K e          (N; M in kg, D in N·s/m, K in N/m)
//! τ = J(q)ᵀ F (+ g)            (N·m)
//! ```
//!
//! Sign convention: `F` is the force applied to the human's hand through
//! the handle; with `K ⪰ 0` it pulls the hand toward `x_m`. `M`, `D`, `K`
//! are symmetric positive semi-definite 3×3 matrices (diagonal ones through
//! the `*_diagonal` builder methods), in the frame of `e`.
//!
//! **PID reading** (paper, after (13)): as a transfer function of `ė`,
//! (13) is a PID controller whose proportional gain is `D_d`, integral gain
//! `K_d` and derivative gain `M_d`, acting on a zero velocity reference.
//! Because the position error `e` is measured, the integral `K_d/s` of `ė`
//! is just `K e`: no integrator state, nothing drifts or winds up.
//!
//! # Discretisation
//!
//! Sample period `T` (s), derivative-filter cutoff `ω_c` (rad/s,
//! `0 < ω_c T ≤ 2`). `ė` and `ë` come from two cascaded bilinear (Tustin)
//! dirty derivatives `h(s) = s ω_c/(s + ω_c)`:
//!
//! ```text
//! β = (2 − ω_c T)/(2 + ω_c T),   γ = 2 ω_c/(2 + ω_c T)
//! v_k = β v_{k−1} + γ (e_k − e_{k−1})        ≈ ė (m/s)
//! a_k = β a_{k−1} + γ (v_k − v_{k−1})        ≈ ë (m/s²)
//! F_k = K e_k + D v_k + M a_k
//! ```
//!
//! i.e. `v = s·ω_c/(s + ω_c)·e` and `a = s²·(ω_c/(s + ω_c))²·e` with
//! `s ↦ (2/T)(z − 1)/(z + 1)`. `β ∈ [0, 1)` (no ringing); at the largest
//! cutoff `ω_c = 2/T`, `β = 0`, `γ = 1/T` and the filters are the plain
//! backward differences `(e_k − e_{k−1})/T` and `(v_k − v_{k−1})/T`. `K e`
//! uses the measured error directly. The coefficients are computed once
//! in [`ImpedanceBuilder::build`]; an update costs three 3×3 mat-vecs, or
//! three products per axis when `K`, `D`, `M` are all diagonal (two when
//! `M = 0`), which `build` detects.
//!
//! After saturation the force is scaled to `|F| ≤ f_max` keeping its
//! direction; `τ = Jᵀ F + g` is then limited per joint
//! ([`TorqueLimitMode`], default: uniform scaling of `Jᵀ F`, which keeps the
//! Cartesian direction and the full gravity compensation) and, optionally,
//! rate limited. [`Status`] reports each active limit.
//!
//! # Configuration, state, faults
//!
//! [`Impedance`] (validated gains, period, cutoff, limits) is immutable;
//! [`ImpedanceState`] holds the filter memory and the last torque. Any
//! non-finite input or state gives zero force and torque and a latched
//! [`Fault`]; [`ImpedanceState::reset`] recovers.
//!
//! **Bumpless gain change.** The state holds only signals in physical
//! units (`e_{k−1}`, `ė`, `ë`, `τ_{k−1}`), never gain-scaled quantities, so
//! passing a different [`Impedance`] to the next update preserves the
//! filter state: the force changes by exactly
//! `ΔK e + ΔD ė + ΔM ë` on top of the normal one-sample evolution, with no
//! derivative kick, and the torque-rate limit (if set) smooths the change
//! of `τ`. Changing `T` or `ω_c` keeps the estimates `ė`, `ë` and changes
//! only how they evolve from then on.
//!
//! # Passivity
//!
//! [`Impedance::passivity`] returns the Colgate–Schenkel margin
//! `b − (T/2)(K + ω_c D + ω_c² M)` per axis (the bound `b > K T/2 + |B|`
//! generalised to the filtered law; see [`PassivityReport`]), and
//! [`ImpedanceBuilder::require_passive`] refuses gains whose margin is not
//! positive.
//!
//! # Example
//!
//! ```
//! use hitl_formation::impedance::{Impedance, ImpedanceState};
//! use hitl_formation::nalgebra::{Matrix3, Vector3};
//!
//! let t = 1e-4_f32; // 10 kHz
//! let cfg = Impedance::builder(t, 2.0 * core::f32::consts::PI * 100.0) // 100 Hz cutoff
//!     .stiffness_diagonal(Vector3::repeat(200.0))
//!     .damping_diagonal(Vector3::repeat(2.0))
//!     .force_limit(10.0)
//!     .torque_limits(Vector3::new(5.0, 5.0, 2.0))
//!     .require_passive(Vector3::repeat(0.5)) // device damping, N·s/m
//!     .build()?;
//! let mut st = ImpedanceState::new();
//! let e = Vector3::new(0.01, 0.0, 0.0); // x_m − x_h, m
//! let out = cfg.step(&mut st, &e, &Matrix3::identity(), None);
//! assert!((out.force.x - 2.0).abs() < 1e-5); // K e, no motion yet
//! assert!(out.status.is_nominal());
//! # Ok::<(), hitl_formation::impedance::ImpedanceError>(())
//! ```

mod config;
mod error;
mod gain;
mod law;
mod passivity;

pub use config::{Impedance, ImpedanceBuilder, TorqueLimitMode};
pub use error::{Fault, ImpedanceError};
pub use law::{ForceOutput, ImpedanceOutput, ImpedanceState, Status};
pub use passivity::PassivityReport;
