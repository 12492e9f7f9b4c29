//! The paper's loop (its §IV scenario), built once at start-up through the
//! library's validating constructors: three elbow arms (the haptic master,
//! agent 0, and two followers), the triangle shape under law (9), the
//! master's impedance law (13), 1 kHz. The values are those of
//! `hitl_workloads::PaperConfig::paper`, the configuration the QEMU image
//! counts; a firmware team would load them from flash instead.

use hitl_formation::arm::ElbowDims;
use hitl_formation::nalgebra::{Isometry3, Vector3};
use hitl_formation::prelude::*;

/// Tick period (s): the 1 kHz of the paper.
pub const PERIOD: f32 = 1e-3;

/// Law (9) on the three agents and three edges of the triangle.
pub type Law = ModifiedLaw<f32, 3, 3>;
/// The loop the tick task owns.
pub type Loop = Hitl<f32, Law, 3, 3>;
/// Its state, owned by the tick task too.
pub type LoopState = HitlState<f32, <Law as FormationLaw<f32, 3>>::State, 3>;
/// Its output, written in place every tick.
pub type LoopOutput = HitlOutput<f32, 3, 3>;

/// Base positions (m, world frame): master, follower 1, follower 2.
const BASES: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [0.45, -0.25, 0.0], [0.45, 0.25, 0.0]];

/// The prescribed tips (m): the master's at `x_offs = (0.2, 0, 0.2)`, the
/// followers' at `x_offs + (0.1, ∓0.12, 0)`.
const TIPS: [[f32; 3]; 3] = [[0.2, 0.0, 0.2], [0.3, -0.12, 0.2], [0.3, 0.12, 0.2]];

fn v3(a: [f32; 3]) -> Vector3<f32> {
    Vector3::new(a[0], a[1], a[2])
}

/// An elbow arm (`d1 = 0.1`, `a2 = a3 = 0.2` m) on a base at `base`, no
/// joint position limits, joint rates limited to `rate` (rad/s).
fn arm(base: [f32; 3], rate: f32) -> Result<Arm3<f32>, Error> {
    let limits = JointLimits::try_new(
        Vector3::repeat(f32::NEG_INFINITY),
        Vector3::repeat(f32::INFINITY),
        Vector3::repeat(rate),
    )?;
    let dims = ElbowDims {
        d1: 0.1,
        a2: 0.2,
        a3: 0.2,
    };
    let base = Isometry3::translation(base[0], base[1], base[2]);
    Ok(Arm3::try_new(Kinematics::Elbow(dims), base, limits)?)
}

/// The loop: law (9) with `δ = 200` 1/(m²·s), `η = 60` 1/m², `ė` from a
/// 50 rad/s difference filter, leader 0; follower joint rates limited to
/// 0.5 rad/s; impedance `K = 300` N/m, `D = 3` N·s/m, `M = 0`, force limit
/// 10 N, filters 200 rad/s; leak 0.5 /s; a master step above 0.05 m per
/// tick is a jump.
///
/// # Errors
/// The first refusal of a constructor or of the loop's builder (which also
/// certifies the sampled law (9) at the period).
pub fn paper_loop() -> Result<Loop, Error> {
    let shape = Formation::from_reference(Graph::<3, 3>::triangle()?, &TIPS.map(v3))?;
    let rate = RateSource::Filtered(DifferenceFilter::try_new(PERIOD, 50.0)?);
    let law = ModifiedLaw::uniform(shape, 200.0, 60.0, rate)?.with_leaders(&[0])?;
    let impedance = Impedance::builder(PERIOD, 200.0)
        .stiffness_diagonal(Vector3::repeat(300.0))
        .damping_diagonal(Vector3::repeat(3.0))
        .mass_diagonal(Vector3::repeat(0.0))
        .force_limit(10.0)
        .build()?;
    let followers = [arm(BASES[1], 0.5)?, arm(BASES[2], 0.5)?];
    Ok(
        Hitl::builder(law, arm(BASES[0], 1e3)?, &followers, impedance)
            .period(PERIOD)
            .leak(0.5)
            .max_master_step(0.05)
            .build()?,
    )
}
