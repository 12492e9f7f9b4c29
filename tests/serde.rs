//! The `serde` feature: every configuration type survives JSON and postcard
//! (the no-alloc format for flash) unchanged, in `f32` and `f64`; a file
//! whose values a constructor refuses is refused with that constructor's
//! error; the bad files of `docs/bad-input.md` give the errors listed there;
//! `examples/configs/paper.toml` is the paper's scenario.

mod common;

use core::fmt::Debug;

use common::*;
use hitl_formation::arm::{
    Arm3, CartesianDims, CylindricalDims, DhChain, DhConvention, DhJoint, ElbowDims, GravityModel,
    JointLimits, Kinematics, LinkMass, RateOptions, ScaraDims, SphericalDims,
};
use hitl_formation::config::{
    RawDifferenceFilter, RawFormation, RawGradientLaw, RawHitl, RawHitlParams, RawImpedance,
    RawJointLimits,
};
use hitl_formation::formation::{
    DifferenceFilter, ExactSolver, Formation, GradientLaw, ModifiedLaw, RateSource, VelocityLimit,
};
use hitl_formation::graph::Graph;
use hitl_formation::hitl::{Hitl, HitlParams};
use hitl_formation::impedance::{Impedance, TorqueLimitMode};
use hitl_formation::{Real, arm::ArmError};
use hitl_sim::{LawKind, PaperScenario};
use hitl_workloads::PaperConfig;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use serde::{Serialize, de::DeserializeOwned};

/// `v` → JSON → value and `v` → postcard (into a stack buffer) → value,
/// both equal to `v`.
fn round_trip<V>(v: &V) -> Result<(), TestCaseError>
where
    V: Serialize + DeserializeOwned + PartialEq + Debug,
{
    let json = serde_json::to_string(v).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let back: V = serde_json::from_str(&json)
        .map_err(|e| TestCaseError::fail(format!("{e} reading back {json}")))?;
    prop_assert_eq!(&back, v, "JSON {}", json);
    let mut buf = [0u8; 4096];
    let bytes = postcard::to_slice(v, &mut buf).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let back: V = postcard::from_bytes(bytes).map_err(|e| TestCaseError::fail(e.to_string()))?;
    prop_assert_eq!(&back, v, "postcard");
    Ok(())
}

/// The JSON of `raw` read as a `V` fails with the message of `expected`,
/// the constructor's error.
fn refused_as<V, R, E>(raw: &R, expected: E) -> Result<(), TestCaseError>
where
    V: DeserializeOwned + Debug,
    R: Serialize,
    E: core::fmt::Display,
{
    let json = serde_json::to_string(raw).map_err(|e| TestCaseError::fail(e.to_string()))?;
    match serde_json::from_str::<V>(&json) {
        Ok(v) => Err(TestCaseError::fail(format!("{json} was accepted as {v:?}"))),
        Err(e) => {
            prop_assert_eq!(e.to_string(), expected.to_string());
            Ok(())
        }
    }
}

// ---- round trips ------------------------------------------------------

/// A formation of the shared cases, its graph and its two laws.
fn formations_and_laws<T>(c: Case, flexible: bool, rate: u8) -> Result<(), TestCaseError>
where
    T: Real + Serialize + DeserializeOwned,
{
    let f = formation::<T, 2>(&c);
    let f = if flexible { f.allow_flexible() } else { f };
    round_trip(f.graph())?;
    round_trip(&f)?;
    let m = f.graph().edge_count();
    let delta: Vec<T> = c.delta[..m].iter().map(|&d| t(d)).collect();
    let eta: Vec<T> = c.eta[..m].iter().map(|&e| t(e)).collect();
    let gradient = GradientLaw::try_new(f.clone(), &delta).unwrap();
    round_trip(&gradient.clone().with_leaders(&[0, c.n - 1]).unwrap())?;
    round_trip(&gradient)?;
    let source = match rate % 3 {
        0 => RateSource::Measured,
        1 => RateSource::Exact(ExactSolver::try_new(t(1e-6), 50 + c.n).unwrap()),
        // A filter whose loop is certified at these gains: the slow period
        // of a loop that is stable anyway is refused at construction.
        _ => RateSource::Filtered(DifferenceFilter::try_new(t(1e-3), t(50.0)).unwrap()),
    };
    let modified = ModifiedLaw::try_new(f, &delta, &eta, source);
    prop_assume!(modified.is_ok(), "the sampled loop is unstable at 1 kHz");
    round_trip(&modified.unwrap().with_leaders(&[0]).unwrap())
}

prop_for_both_floats!(
    formation_graph_and_laws_round_trip,
    32,
    (c in case(2), flexible in any::<bool>(), rate in any::<u8>()),
    formations_and_laws::<T>(c, flexible, rate)
);

/// The small parameter types: filters, solver, velocity and rate limits.
fn options<T>(p: [f64; 4], iterations: usize, raw: bool) -> Result<(), TestCaseError>
where
    T: Real + Serialize + DeserializeOwned,
{
    let filter = if raw {
        DifferenceFilter::<T>::raw(t(p[0])).unwrap()
    } else {
        DifferenceFilter::<T>::try_new(t(p[0]), t(p[1])).unwrap()
    };
    round_trip(&filter)?;
    round_trip(&filter.allow_unstable())?;
    round_trip(&ExactSolver::<T>::try_new(t(p[2]), iterations).unwrap())?;
    round_trip(&VelocityLimit::<T>::try_new(t(p[3])).unwrap())?;
    round_trip(&RateOptions::<T>::try_new(t(p[1]), t(p[2])).unwrap())
}

prop_for_both_floats!(
    options_round_trip,
    64,
    (p in prop::array::uniform4(1e-4..1e3f64), iterations in 1..1000usize, raw in any::<bool>()),
    options::<T>(p, iterations, raw)
);

/// Every kinematic model, on a turned and moved base, with limits of
/// every kind (finite, infinite, left out).
fn arms<T>(p: [f64; 9], which: u8, limits: u8) -> Result<(), TestCaseError>
where
    T: Real + Serialize + DeserializeOwned,
{
    let [a, b, c, rx, ry, rz, x, y, z] = p.map(|v| t::<T>(v));
    let joint = |i: T| DhJoint::Revolute {
        a: a * i,
        alpha: rx,
        d: b,
        offset: ry,
    };
    let slider = DhJoint::Prismatic {
        a: c,
        alpha: rz,
        theta: rx,
        offset: a,
    };
    let conv = [DhConvention::Standard, DhConvention::Modified][usize::from(which & 1)];
    let chain = DhChain::try_new(
        conv,
        [joint(T::one()), slider, joint(t(0.5))],
        v3(0.0, 0.0, 0.1),
    );
    round_trip(chain.as_ref().unwrap())?;
    let kinematics = match which % 6 {
        0 => Kinematics::Elbow(ElbowDims {
            d1: a,
            a2: b,
            a3: c,
        }),
        1 => Kinematics::Scara(ScaraDims {
            d1: a,
            a1: b,
            a2: c,
        }),
        2 => Kinematics::Spherical(SphericalDims { d1: a, d2: b }),
        3 => Kinematics::Cylindrical(CylindricalDims { d1: a }),
        4 => Kinematics::Cartesian(CartesianDims {
            offset: v3(p[0], p[1], p[2]),
        }),
        _ => Kinematics::Dh(chain.unwrap()),
    };
    let inf = t::<T>(f64::INFINITY);
    let lims = match limits % 3 {
        0 => JointLimits::unbounded(),
        1 => JointLimits::rates(Vector3::new(a, b, c)).unwrap(),
        _ => JointLimits::try_new(
            -Vector3::new(a, b, inf),
            Vector3::new(b, c, inf),
            Vector3::repeat(a),
        )
        .unwrap(),
    };
    let rotation = UnitQuaternion::from_euler_angles(rx, ry, rz);
    let base = Isometry3::from_parts(Translation3::new(x, y, z), rotation);
    let arm = Arm3::try_new(kinematics, base, lims);
    prop_assume!(arm.is_ok(), "{:?}", arm);
    let arm = arm.unwrap();
    round_trip(arm.limits())?;
    round_trip(&arm)
}

prop_for_both_floats!(
    arms_round_trip,
    64,
    (p in prop::array::uniform9(0.05..1.0f64), which in any::<u8>(), limits in any::<u8>()),
    arms::<T>(p, which, limits)
);

/// Impedance configurations: diagonal or full symmetric gains, with and
/// without each limit, both torque-limit modes.
fn impedances<T>(g: [f64; 9], flags: u8) -> Result<(), TestCaseError>
where
    T: Real + Serialize + DeserializeOwned,
{
    let [k, d, m, off, f_max, tau, rho, period, wc] = g;
    let full = flags & 1 != 0;
    // K = k I + off (11ᵀ): positive definite for off ≥ 0.
    let gain = |x: f64| {
        let ones = if full { off } else { 0.0 };
        Matrix3::from_fn(|r, c| t::<T>(if r == c { x + ones } else { ones }))
    };
    let period = period * 1e-3;
    let mut b = Impedance::builder(t::<T>(period), t(wc.min(1.9 / period)))
        .stiffness(gain(k * 1e3))
        .damping(gain(d * 10.0))
        .mass(gain(m));
    if flags & 2 != 0 {
        b = b.force_limit(t(f_max * 20.0));
    }
    if flags & 4 != 0 {
        b = b.torque_limits(Vector3::repeat(t(tau * 10.0)));
    }
    if flags & 8 != 0 {
        b = b.torque_rate_limit(v3(rho * 1e3, rho * 2e3, rho * 3e3));
    }
    if flags & 16 != 0 {
        b = b.torque_limit_mode(TorqueLimitMode::ClampPerJoint);
    }
    round_trip(&b.build().unwrap())
}

prop_for_both_floats!(
    impedance_round_trip,
    64,
    (g in prop::array::uniform9(0.01..1.0f64), flags in any::<u8>()),
    impedances::<T>(g, flags)
);

/// HITL parameters, every option set or left to its default.
fn hitl_params<T>(p: [f64; 5], ages: (u32, u32), flags: u8) -> Result<(), TestCaseError>
where
    T: Real + Serialize + DeserializeOwned,
{
    let some = |bit: u8, v: f64| (flags & bit != 0).then(|| t::<T>(v));
    let raw = RawHitlParams {
        period: t(p[0] * 1e-2),
        leak: t(p[1]),
        speed_limit: some(1, p[2]),
        rate: RateOptions::try_new(t(p[3]), t(p[4])).unwrap(),
        max_age: ages.0,
        max_master_step: some(2, p[3] * 0.1),
        max_follower_step: some(4, p[4] * 0.1),
        freeze_ticks: ages.1,
    };
    round_trip(&HitlParams::try_from(raw).unwrap())
}

prop_for_both_floats!(
    hitl_params_round_trip,
    64,
    (p in prop::array::uniform5(0.01..2.0f64), ages in (0..100u32, 0..100u32), flags in any::<u8>()),
    hitl_params::<T>(p, ages, flags)
);

/// The paper's configuration and scenario, with its gains moved.
fn paper<T>(delta: f64, eta: f64, rest: Option<f64>) -> Result<(), TestCaseError>
where
    T: Real + Serialize + DeserializeOwned,
{
    let mut s = PaperScenario::<T>::paper(LawKind::Modified, false);
    s.config.delta = t(delta);
    s.config.eta = t(eta);
    s.rest_after = rest.map(t);
    round_trip(&s.config)?;
    round_trip(&s)
}

prop_for_both_floats!(
    paper_round_trip,
    16,
    (delta in 50.0..250.0f64, eta in 0.0..80.0f64, rest in proptest::option::of(0.0..20.0f64)),
    paper::<T>(delta, eta, rest)
);

/// The paper's loop with moved gains, with and without gravity
/// compensation of the master: a loop has no `PartialEq` (its law's
/// precomputed terms follow from the rest), so its file forms compare.
fn hitl_loops<T>(delta: f64, eta: f64, mass: f64) -> Result<(), TestCaseError>
where
    T: Real + Serialize + DeserializeOwned,
{
    let mut c = PaperConfig::<T>::paper();
    c.delta = t(delta);
    c.eta = t(eta);
    let law = c.modified_law().unwrap();
    let hitl = c.hitl(law.clone()).unwrap();
    let link = LinkMass {
        mass: t::<T>(mass),
        com: v3(0.0, 0.0, 0.1),
    };
    let gravity = GravityModel::try_with_standard_gravity([link; 3]).unwrap();
    round_trip(&gravity)?;
    let followers = c.followers().unwrap();
    let weighed = Hitl::builder(law, c.master().unwrap(), &followers, c.impedance().unwrap())
        .params(hitl.params())
        .gravity(gravity)
        .build()
        .unwrap();
    for h in [hitl, weighed] {
        let json = serde_json::to_string(&h).unwrap();
        let back: Hitl<T, ModifiedLaw<T, 3, 3>, 3, 3> = serde_json::from_str(&json).unwrap();
        prop_assert_eq!(RawHitl::from(back), RawHitl::from(h.clone()));
        let mut buf = [0u8; 4096];
        let bytes = postcard::to_slice(&h, &mut buf).unwrap();
        let back: Hitl<T, ModifiedLaw<T, 3, 3>, 3, 3> = postcard::from_bytes(bytes).unwrap();
        prop_assert_eq!(RawHitl::from(back), RawHitl::from(h));
    }
    Ok(())
}

prop_for_both_floats!(
    hitl_round_trip,
    8,
    (delta in 50.0..250.0f64, eta in 0.0..80.0f64, mass in 0.0..2.0f64),
    hitl_loops::<T>(delta, eta, mass)
);

// ---- invalid values are the constructors' refusals ----------------------

/// A formation, a law, a filter, limits, an impedance and HITL parameters,
/// each with one value out of range, refused with the error the
/// constructor gives for it.
fn refusals<T>(bad: f64, k: usize) -> Result<(), TestCaseError>
where
    T: Real + Serialize + DeserializeOwned,
{
    let graph = Graph::<3, 3>::triangle().unwrap();
    let mut d = [t::<T>(1.0); 3];
    d[k % 3] = t(bad);
    let formation = RawFormation::<T, 3, 3> {
        graph: graph.clone(),
        distances: d.iter().copied().collect(),
        allow_flexible: false,
    };
    let expected = Formation::from_distances(graph.clone(), &d).unwrap_err();
    refused_as::<Formation<T, 3, 3>, _, _>(&formation, expected)?;

    let good = Formation::from_distances(graph, &[t::<T>(1.0); 3]).unwrap();
    let law = RawGradientLaw {
        formation: good.clone(),
        delta: d.iter().copied().collect(),
        leaders: [0].into_iter().collect(),
    };
    let expected = GradientLaw::try_new(good, &d).unwrap_err();
    refused_as::<GradientLaw<T, 3, 3>, _, _>(&law, expected)?;

    let filter = RawDifferenceFilter {
        period: t::<T>(1e-3),
        cutoff: Some(t(bad)),
        allow_unstable: false,
    };
    let expected = DifferenceFilter::try_new(t::<T>(1e-3), t(bad)).unwrap_err();
    refused_as::<DifferenceFilter<T>, _, _>(&filter, expected)?;

    let lo = v3::<T>(0.0, 0.0, 0.0);
    let hi = Vector3::repeat(t::<T>(bad));
    let entries = |v: Vector3<T>| [0, 1, 2].map(|i| Some(v[i]));
    let limits = RawJointLimits {
        lo: Some(entries(lo)),
        hi: Some(entries(hi)),
        rate: None,
    };
    let expected: ArmError = JointLimits::try_new(lo, hi, Vector3::repeat(t(1.0))).unwrap_err();
    refused_as::<JointLimits<T>, _, _>(&limits, expected)?;

    let mut imp = hitl_formation::config::RawImpedance::from(
        Impedance::builder(t::<T>(1e-3), t(200.0)).build().unwrap(),
    );
    imp.stiffness = Matrix3::identity() * t::<T>(bad);
    let expected = Impedance::builder(t::<T>(1e-3), t(200.0))
        .stiffness(imp.stiffness)
        .build();
    refused_as::<Impedance<T>, RawImpedance<T>, _>(&imp, expected.unwrap_err())?;

    let params = RawHitlParams {
        period: t::<T>(1e-3),
        leak: t(bad),
        speed_limit: None,
        rate: RateOptions::default(),
        max_age: 10,
        max_master_step: None,
        max_follower_step: None,
        freeze_ticks: 50,
    };
    let expected = HitlParams::try_from(params).unwrap_err();
    refused_as::<HitlParams<T>, _, _>(&params, expected)
}

prop_for_both_floats!(
    invalid_values_are_refused_with_the_constructors_error,
    64,
    (bad in -1e3..-1e-3f64, k in 0..3usize),
    refusals::<T>(bad, k)
);

// ---- the shipped file and the bad files of docs/bad-input.md ----------

const PAPER_TOML: &str = include_str!("../examples/configs/paper.toml");

/// `examples/configs/paper.toml` is `PaperScenario::paper` (whose
/// `config` is `PaperConfig::paper`), in both float types.
fn paper_toml_is_the_paper_scenario<T>()
where
    T: Real + DeserializeOwned,
{
    let file: PaperScenario<T> = toml::from_str(PAPER_TOML).unwrap();
    assert_eq!(file, PaperScenario::paper(LawKind::Modified, false));
    assert_eq!(file.config, PaperConfig::paper());
}

for_both_floats!(paper_toml_is_the_paper_scenario);

/// `examples/configs/paper_loop.toml` is the loop `PaperConfig::paper`
/// builds around law (9) (in `f64`, the type its distances were written
/// from).
#[test]
fn paper_loop_toml_is_the_paper_loop() {
    let text = include_str!("../examples/configs/paper_loop.toml");
    let file: Hitl<f64, ModifiedLaw<f64, 3, 3>, 3, 3> = toml::from_str(text).unwrap();
    let c = PaperConfig::<f64>::paper();
    let paper = c.hitl(c.modified_law().unwrap()).unwrap();
    assert_eq!(RawHitl::from(file), RawHitl::from(paper));
}

/// Parts that each pass but do not fit together are refused by the
/// loop's builder: a tick period that is not the impedance's, one
/// follower for two followers.
#[test]
fn a_loop_file_whose_parts_do_not_fit_is_refused_by_the_builder() {
    type Loop = Hitl<f64, ModifiedLaw<f64, 3, 3>, 3, 3>;
    let text = include_str!("../examples/configs/paper_loop.toml");
    let params = "[params]\nperiod = 0.001";
    assert!(text.contains(params));
    let slow = text.replacen(params, "[params]\nperiod = 0.002", 1);
    let e = toml::from_str::<Loop>(&slow).unwrap_err();
    assert_eq!(
        e.message(),
        "the sample period of `impedance` differs from the tick period"
    );
    let second = text.rfind("[[followers]]").unwrap();
    let end = text[second..].find("[impedance]").unwrap() + second;
    let one = format!("{}{}", &text[..second], &text[end..]);
    let e = toml::from_str::<Loop>(&one).unwrap_err();
    assert_eq!(e.message(), "1 follower arms for 2 followers");
}

/// paper.toml with `line` replaced, or removed when `by` is empty.
fn edited(line: &str, by: &str) -> String {
    assert!(PAPER_TOML.contains(line), "{line}");
    PAPER_TOML.replacen(line, by, 1)
}

fn toml_error(text: &str) -> String {
    let e = toml::from_str::<PaperScenario<f64>>(text).unwrap_err();
    e.message().to_string()
}

#[test]
fn bad_toml_files_name_the_field_and_the_value() {
    let delta = "delta = 200.0                 # δ of laws (6) and (9) (1/(m²·s))";
    assert_eq!(toml_error(&edited(delta, "")), "missing field `delta`");
    assert_eq!(
        toml_error(&edited(delta, "delta = \"fast\"")),
        "invalid type: string \"fast\", expected f64"
    );
    assert_eq!(
        toml_error(&edited(delta, "delta = nan")),
        "formation law: gain `delta` of edge 0 = NaN must be finite and > 0"
    );
    assert_eq!(
        toml_error(&edited(delta, "delta = -200.0")),
        "formation law: gain `delta` of edge 0 = -200 must be finite and > 0"
    );
    let cutoff = "impedance_cutoff = 200.0      # impedance filters (rad/s)";
    assert_eq!(
        toml_error(&edited(cutoff, "impedance_cutoff = 3000.0")),
        "impedance: impedance parameter `cutoff` is out of range"
    );
    assert!(
        toml_error(&edited("duration = 20.0", "duratoin = 20.0"))
            .starts_with("unknown field `duratoin`")
    );
    // The simulation's own settings are checked by its models.
    assert_eq!(
        toml_error(&edited("duration = 20.0", "duration = -20.0")),
        "parameter `duration` must be positive, got -20"
    );
}

#[test]
fn bad_json_files_name_the_field_and_the_value() {
    let json =
        serde_json::to_string(&PaperScenario::<f64>::paper(LawKind::Modified, false)).unwrap();
    let delta = "\"delta\":200.0";
    assert!(json.contains(delta));
    let error = |by: &str| {
        let text = json.replacen(delta, by, 1);
        let e = serde_json::from_str::<PaperScenario<f64>>(&text).unwrap_err();
        e.to_string()
    };
    // JSON has no NaN: the token is a syntax error, and `null` is no number.
    assert!(error("\"delta\":NaN").starts_with("expected value at line 1"));
    assert!(error("\"delta\":null").starts_with("invalid type: null, expected f64 at line 1"));
    assert!(error("\"delta\":-200.0").starts_with(
        "formation law: gain `delta` of edge 0 = -200 must be finite and > 0 at line 1"
    ));

    // A triangle whose sides break the triangle inequality: 1 + 1 < 3.
    let triangle = r#"{"graph": {"agents": 3, "edges": [[0, 1], [0, 2], [1, 2]]}, "distances": [1.0, 1.0, 3.0]}"#;
    let e = serde_json::from_str::<Formation<f64, 3, 3>>(triangle).unwrap_err();
    let expected = Formation::from_distances(Graph::<3, 3>::triangle().unwrap(), &[1.0, 1.0, 3.0]);
    assert!(
        e.to_string()
            .starts_with(&expected.unwrap_err().to_string()),
        "{e}"
    );
    assert!(
        e.to_string()
            .starts_with("distances of triangle (0, 1, 2) violate the triangle inequality"),
        "{e}"
    );
    // More edges than the capacity E: the list is refused by its length.
    let four = r#"{"agents": 3, "edges": [[0, 1], [0, 2], [1, 2], [0, 1]]}"#;
    assert!(
        serde_json::from_str::<Graph<3, 3>>(four)
            .unwrap_err()
            .to_string()
            .starts_with("invalid length")
    );
}
