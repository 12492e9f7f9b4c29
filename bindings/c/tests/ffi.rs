//! The exported functions called as C calls them, for `f32` and `f64`:
//! results bit-identical to the library's on the same values (FK+J of
//! every arm kind, laws (6) and (9)), every refusal with its status and
//! field, storage checks on both sides of their limits, and the tick's
//! handling of bad readings.

#[path = "../../../tests/common/mod.rs"]
mod common;

use core::ffi::{CStr, c_void};
use core::ptr::{null, null_mut};

use common::{Rng, for_both_floats, t};
use hitl_formation::Real;
use hitl_formation::arm::{
    Arm3, CartesianDims, CylindricalDims, DhChain, DhConvention, DhJoint, ElbowDims, JointLimits,
    Kinematics, ScaraDims, SphericalDims,
};
use hitl_formation::formation::{
    Formation, FormationLaw, GradientLaw, LawInput, ModifiedLaw, RateSource,
};
use hitl_formation::graph::Graph;
use hitl_formation_c::*;
use nalgebra::{Matrix4, Rotation3, Vector3};

/// The exported functions and constants of one float type.
trait Abi: Real + Default {
    const LOOP: (usize, usize);
    const ARM: (usize, usize);
    const LAW: (usize, usize);
    unsafe fn loop_init(
        s: *mut c_void,
        len: usize,
        cfg: *const hitl_config<Self>,
        out: *mut *mut hitl_loop<Self>,
        d: *mut hitl_error_detail,
    ) -> hitl_status;
    unsafe fn loop_tick(
        l: *mut hitl_loop<Self>,
        i: *const hitl_input<Self>,
        o: *mut hitl_output<Self>,
    ) -> hitl_status;
    unsafe fn loop_reset(l: *mut hitl_loop<Self>) -> hitl_status;
    unsafe fn arm_init(
        s: *mut c_void,
        len: usize,
        cfg: *const hitl_arm_config<Self>,
        out: *mut *mut hitl_arm<Self>,
        d: *mut hitl_error_detail,
    ) -> hitl_status;
    unsafe fn fk_jacobian(
        a: *const hitl_arm<Self>,
        q: *const Self,
        p: *mut Self,
        j: *mut Self,
    ) -> hitl_status;
    unsafe fn law_init(
        s: *mut c_void,
        len: usize,
        f: *const hitl_formation_config<Self>,
        l: *const hitl_law_config<Self>,
        out: *mut *mut hitl_law<Self>,
        d: *mut hitl_error_detail,
    ) -> hitl_status;
    unsafe fn law_compute(
        l: *mut hitl_law<Self>,
        x: *const Self,
        v: *const Self,
        n: usize,
        u: *mut Self,
        d: *mut hitl_error_detail,
    ) -> hitl_status;
}

macro_rules! abi {
    ($t:ty, $loop:expr, $arm:expr, $law:expr, $li:ident, $lt:ident, $lr:ident, $ai:ident,
     $fk:ident, $wi:ident, $wc:ident) => {
        impl Abi for $t {
            const LOOP: (usize, usize) = $loop;
            const ARM: (usize, usize) = $arm;
            const LAW: (usize, usize) = $law;
            unsafe fn loop_init(
                s: *mut c_void,
                len: usize,
                cfg: *const hitl_config<Self>,
                out: *mut *mut hitl_loop<Self>,
                d: *mut hitl_error_detail,
            ) -> hitl_status {
                // SAFETY: the caller keeps the exported function's contract.
                unsafe { $li(s, len, cfg, out, d) }
            }
            unsafe fn loop_tick(
                l: *mut hitl_loop<Self>,
                i: *const hitl_input<Self>,
                o: *mut hitl_output<Self>,
            ) -> hitl_status {
                // SAFETY: the caller keeps the exported function's contract.
                unsafe { $lt(l, i, o) }
            }
            unsafe fn loop_reset(l: *mut hitl_loop<Self>) -> hitl_status {
                // SAFETY: the caller keeps the exported function's contract.
                unsafe { $lr(l) }
            }
            unsafe fn arm_init(
                s: *mut c_void,
                len: usize,
                cfg: *const hitl_arm_config<Self>,
                out: *mut *mut hitl_arm<Self>,
                d: *mut hitl_error_detail,
            ) -> hitl_status {
                // SAFETY: the caller keeps the exported function's contract.
                unsafe { $ai(s, len, cfg, out, d) }
            }
            unsafe fn fk_jacobian(
                a: *const hitl_arm<Self>,
                q: *const Self,
                p: *mut Self,
                j: *mut Self,
            ) -> hitl_status {
                // SAFETY: the caller keeps the exported function's contract.
                unsafe { $fk(a, q, p, j) }
            }
            unsafe fn law_init(
                s: *mut c_void,
                len: usize,
                f: *const hitl_formation_config<Self>,
                l: *const hitl_law_config<Self>,
                out: *mut *mut hitl_law<Self>,
                d: *mut hitl_error_detail,
            ) -> hitl_status {
                // SAFETY: the caller keeps the exported function's contract.
                unsafe { $wi(s, len, f, l, out, d) }
            }
            unsafe fn law_compute(
                l: *mut hitl_law<Self>,
                x: *const Self,
                v: *const Self,
                n: usize,
                u: *mut Self,
                d: *mut hitl_error_detail,
            ) -> hitl_status {
                // SAFETY: the caller keeps the exported function's contract.
                unsafe { $wc(l, x, v, n, u, d) }
            }
        }
    };
}

abi!(
    f32,
    (HITL_LOOP_F32_SIZE, HITL_LOOP_F32_ALIGN),
    (HITL_ARM_F32_SIZE, HITL_ARM_F32_ALIGN),
    (HITL_LAW_F32_SIZE, HITL_LAW_F32_ALIGN),
    hitl_loop_init_f32,
    hitl_loop_tick_f32,
    hitl_loop_reset_f32,
    hitl_arm_init_f32,
    hitl_arm_fk_jacobian_f32,
    hitl_law_init_f32,
    hitl_law_compute_f32
);
abi!(
    f64,
    (HITL_LOOP_F64_SIZE, HITL_LOOP_F64_ALIGN),
    (HITL_ARM_F64_SIZE, HITL_ARM_F64_ALIGN),
    (HITL_LAW_F64_SIZE, HITL_LAW_F64_ALIGN),
    hitl_loop_init_f64,
    hitl_loop_tick_f64,
    hitl_loop_reset_f64,
    hitl_arm_init_f64,
    hitl_arm_fk_jacobian_f64,
    hitl_law_init_f64,
    hitl_law_compute_f64
);

/// Caller storage aligned to 16 bytes, more than any handle needs, so that
/// an offset makes it misaligned on purpose.
#[repr(C, align(16))]
struct Storage([u8; 16 * 1024]);

impl Storage {
    fn new() -> Box<Self> {
        Box::new(Storage([0; 16 * 1024]))
    }
    fn at(&mut self, offset: usize) -> *mut c_void {
        self.0[offset..].as_mut_ptr().cast()
    }
}

fn empty_detail() -> hitl_error_detail {
    hitl_error_detail {
        status: hitl_status::HITL_OK,
        field: null(),
        message: [0; HITL_MESSAGE_LEN],
    }
}

/// The detail's field and message.
fn shown(d: &hitl_error_detail) -> (String, String) {
    let field = if d.field.is_null() {
        String::new()
    } else {
        // SAFETY: the library writes a static NUL-terminated field.
        unsafe { CStr::from_ptr(d.field) }
            .to_string_lossy()
            .into_owned()
    };
    // SAFETY: the message is NUL-terminated within its buffer.
    let msg = unsafe { CStr::from_ptr(d.message.as_ptr()) };
    (field, msg.to_string_lossy().into_owned())
}

/// An elbow arm config of the paper's dimensions on a base at `(x, y, 0)` m.
fn elbow<T: Real + Default>(x: f64, y: f64, rate: f64) -> hitl_arm_config<T> {
    let mut a = hitl_arm_config::<T> {
        kind: HITL_ARM_ELBOW,
        dims: [t(0.1), t(0.2), t(0.2)],
        base_position: [t(x), t(y), T::zero()],
        q_min: [t(f64::NEG_INFINITY); 3],
        q_max: [t(f64::INFINITY); 3],
        rate_max: [t(rate); 3],
        ..Default::default()
    };
    a.base_rotation[0] = T::one();
    a.base_rotation[4] = T::one();
    a.base_rotation[8] = T::one();
    a
}

/// The paper's loop, as `tests/paper_loop.c` configures it.
fn paper<T: Real + Default>() -> hitl_config<T> {
    let mut c = hitl_config::<T>::default();
    c.formation.agent_count = 3;
    c.formation.edge_count = 3;
    c.formation.edges[..3].copy_from_slice(&[[0, 1], [0, 2], [1, 2]]);
    c.formation.shape = HITL_SHAPE_REFERENCE;
    c.formation.reference[..3].copy_from_slice(&[
        [t(0.2), t(0.0), t(0.2)],
        [t::<T>(0.2) + t(0.1), t(-0.12), t(0.2)],
        [t::<T>(0.2) + t(0.1), t(0.12), t(0.2)],
    ]);
    c.law = hitl_law_config {
        kind: HITL_LAW_MODIFIED,
        delta: [t(200.0); HITL_MAX_EDGES],
        eta: [t(60.0); HITL_MAX_EDGES],
        rate_source: HITL_RATE_FILTERED,
        rate_period: t(1e-3),
        rate_cutoff: t(50.0),
        leader_count: 1,
        leaders: [0; HITL_MAX_AGENTS],
    };
    c.master = elbow(0.0, 0.0, 1e3);
    c.follower_count = 2;
    c.followers[0] = elbow(0.45, -0.25, 0.5);
    c.followers[1] = elbow(0.45, 0.25, 0.5);
    c.impedance = hitl_impedance_config {
        period: t(1e-3),
        cutoff: t(200.0),
        stiffness: [t(300.0); 3],
        damping: [t(3.0); 3],
        mass: [T::zero(); 3],
        force_limit: t(10.0),
    };
    c.period = t(1e-3);
    c.leak = t(0.5);
    c.max_master_step = t(0.05);
    c.max_age = 10;
    c.freeze_ticks = 50;
    c
}

/// `hitl_loop_init` of `cfg` into fresh storage: the status, the detail,
/// and the storage with the loop.
fn init_loop<T: Abi>(
    cfg: &hitl_config<T>,
) -> (
    hitl_status,
    hitl_error_detail,
    Box<Storage>,
    *mut hitl_loop<T>,
) {
    let mut s = Storage::new();
    let mut d = empty_detail();
    let mut lp = null_mut();
    // SAFETY: valid pointers; the storage outlives the loop.
    let st = unsafe { T::loop_init(s.at(0), T::LOOP.0, cfg, &mut lp, &mut d) };
    (st, d, s, lp)
}

/// Init refuses null, short and misaligned storage, and accepts storage of
/// exactly the size.
fn storage_is_checked<T: Abi>() {
    let cfg = paper::<T>();
    let (size, align) = T::LOOP;
    let mut s = Storage::new();
    let mut lp = null_mut();
    let mut d = empty_detail();
    let init =
        |p: *mut c_void, len: usize, lp: &mut *mut hitl_loop<T>, d: &mut hitl_error_detail| {
            // SAFETY: `p` is null or in `s` with `len` bytes after it.
            unsafe { T::loop_init(p, len, &cfg, lp, d) }
        };
    assert_eq!(
        init(null_mut(), size, &mut lp, &mut d),
        hitl_status::HITL_ERR_NULL
    );
    assert_eq!(shown(&d).0, "storage");
    assert_eq!(
        init(s.at(0), size - 1, &mut lp, &mut d),
        hitl_status::HITL_ERR_STORAGE_SIZE
    );
    assert_eq!(
        init(s.at(align / 2), size, &mut lp, &mut d),
        hitl_status::HITL_ERR_ALIGN
    );
    assert!(lp.is_null(), "no handle on a refusal");
    assert_eq!(
        init(s.at(align), size, &mut lp, &mut d),
        hitl_status::HITL_OK
    );
    assert_eq!(lp.cast::<c_void>(), s.at(align));
    assert_eq!((d.status, d.field), (hitl_status::HITL_OK, null()));
    // SAFETY: null pointers where the function must refuse them.
    let null_cfg = unsafe { T::loop_init(s.at(0), size, null(), &mut lp, null_mut()) };
    assert_eq!(null_cfg, hitl_status::HITL_ERR_NULL);
    // SAFETY: as above.
    let null_out = unsafe { T::loop_init(s.at(0), size, &cfg, null_mut(), &mut d) };
    assert_eq!(
        (null_out, shown(&d).0.as_str()),
        (hitl_status::HITL_ERR_NULL, "out")
    );
}

/// Each kind of mistake in the config is refused with its status and the
/// field at fault, and the library's message where it is the library's.
fn refusals_name_the_field<T: Abi>() {
    type Edit<T> = fn(&mut hitl_config<T>);
    let cases: [(Edit<T>, hitl_status, &str, &str); 9] = [
        (
            |c| c.followers[1].dims[1] = t(-0.2),
            hitl_status::HITL_ERR_ARM,
            "followers[1]",
            "a2",
        ),
        (
            |c| c.law.delta[1] = T::zero(),
            hitl_status::HITL_ERR_LAW,
            "law",
            "gain `delta` of edge 1 = 0",
        ),
        (
            |c| c.master.kind = 99,
            hitl_status::HITL_ERR_KIND,
            "master",
            "",
        ),
        (
            |c| c.law.rate_source = 7,
            hitl_status::HITL_ERR_KIND,
            "law.rate_source",
            "",
        ),
        (
            |c| c.formation.agent_count = 7,
            hitl_status::HITL_ERR_LENGTH,
            "formation.agent_count",
            "",
        ),
        (
            |c| c.formation.edge_count = 16,
            hitl_status::HITL_ERR_LENGTH,
            "formation.edge_count",
            "",
        ),
        (
            |c| c.follower_count = 6,
            hitl_status::HITL_ERR_LENGTH,
            "follower_count",
            "",
        ),
        (
            |c| c.law.leader_count = 7,
            hitl_status::HITL_ERR_LENGTH,
            "law.leader_count",
            "",
        ),
        (
            |c| c.impedance.period = t(2e-3),
            hitl_status::HITL_ERR_HITL,
            "hitl",
            "impedance",
        ),
    ];
    for (edit, status, field, message) in cases {
        let mut cfg = paper::<T>();
        edit(&mut cfg);
        let (st, d, _s, lp) = init_loop(&cfg);
        let (f, m) = shown(&d);
        assert_eq!((st, d.status, f.as_str()), (status, status, field), "{m}");
        assert!(m.contains(message), "{m:?} lacks {message:?}");
        assert!(lp.is_null());
    }
    // The limits themselves pass the length checks: 6 agents, 15 edges
    // reach the library (whose graph then refuses edges on 3 agents).
    let mut cfg = paper::<T>();
    cfg.formation.edge_count = 15;
    let (st, d, _s, _) = init_loop(&cfg);
    assert_eq!(
        (st, shown(&d).0.as_str()),
        (hitl_status::HITL_ERR_GRAPH, "formation.edges")
    );
}

fn input<T: Real + Default>(q: [[f64; 3]; 3]) -> hitl_input<T> {
    let mut i = hitl_input::<T> {
        q_master: q[0].map(t),
        follower_count: 2,
        ..Default::default()
    };
    i.followers[0].q = q[1].map(t);
    i.followers[1].q = q[2].map(t);
    i
}

/// The start pose of `tests/paper_loop.c`, followers off the shape.
const Q: [[f64; 3]; 3] = [
    [0.0, 1.441244, -1.955193],
    [2.5, 1.35, -1.84],
    [-2.49, 1.54, -2.06],
];

/// Bad readings are flagged with the safe output; only a reading count
/// above the capacity, or a null pointer, fails the call.
fn tick_flags_bad_readings<T: Abi>() {
    let (st, _, _s, lp) = init_loop(&paper::<T>());
    assert_eq!(st, hitl_status::HITL_OK);
    let mut out = hitl_output::<T>::default();
    let tick = |i: &hitl_input<T>, o: &mut hitl_output<T>| {
        // SAFETY: `lp` is a live loop; `i` and `o` are valid.
        unsafe { T::loop_tick(lp, i, o) }
    };
    assert_eq!(tick(&input(Q), &mut out), hitl_status::HITL_OK);
    assert_eq!(out.flags.fault, HITL_FAULT_NONE);
    let moved = out;
    assert!(moved.follower_rates[1].iter().any(|v| *v != T::zero()));

    let mut nan = input::<T>(Q);
    nan.q_master[1] = t(f64::NAN);
    assert_eq!(tick(&nan, &mut out), hitl_status::HITL_OK);
    assert_eq!(out.flags.fault, HITL_FAULT_NON_FINITE_MASTER);
    assert_eq!(
        (out.torque, out.follower_rates[1]),
        ([T::zero(); 3], [T::zero(); 3])
    );

    let mut one = input::<T>(Q);
    one.follower_count = 1;
    assert_eq!(tick(&one, &mut out), hitl_status::HITL_OK);
    assert_eq!(out.flags.fault, HITL_FAULT_FOLLOWER_COUNT);

    // The capacity, HITL_MAX_FOLLOWERS, is a count the loop can judge (and
    // fault on); one more is refused with the output untouched.
    let mut five = input::<T>(Q);
    five.follower_count = HITL_MAX_FOLLOWERS as u32;
    assert_eq!(tick(&five, &mut out), hitl_status::HITL_OK);
    assert_eq!(out.flags.fault, HITL_FAULT_FOLLOWER_COUNT);
    five.follower_count += 1;
    let before = out;
    assert_eq!(tick(&five, &mut out), hitl_status::HITL_ERR_LENGTH);
    assert_eq!(out, before);

    // SAFETY: null pointers, which the function must refuse.
    let null_in = unsafe { T::loop_tick(lp, null(), &mut out) };
    // SAFETY: as above.
    let null_loop = unsafe { T::loop_tick(null_mut(), &input(Q), &mut out) };
    assert_eq!(
        (null_in, null_loop),
        (hitl_status::HITL_ERR_NULL, hitl_status::HITL_ERR_NULL)
    );
    // SAFETY: as above.
    let null_reset = unsafe { T::loop_reset(null_mut()) };
    assert_eq!(null_reset, hitl_status::HITL_ERR_NULL);
}

/// After a reset the loop gives what a fresh one gives.
fn reset_restarts_the_loop<T: Abi>() {
    let (_, _, _s, lp) = init_loop(&paper::<T>());
    let mut first = hitl_output::<T>::default();
    let mut out = hitl_output::<T>::default();
    let q2 = [Q[0], [2.51, 1.35, -1.84], Q[2]];
    // SAFETY: `lp` is a live loop; the other pointers are valid.
    unsafe {
        T::loop_tick(lp, &input(Q), &mut first);
        T::loop_tick(lp, &input(q2), &mut out);
        assert_ne!(out, first);
        assert_eq!(T::loop_reset(lp), hitl_status::HITL_OK);
        T::loop_tick(lp, &input(Q), &mut out);
    }
    assert_eq!(out, first);
}

for_both_floats!(
    storage_is_checked,
    refusals_name_the_field,
    tick_flags_bad_readings,
    reset_restarts_the_loop,
    fk_jacobian_matches_the_library,
    laws_match_the_library,
);

/// A rotation matrix from three angles (rad), row-major, and its `T` copy.
fn rotation<T: Real>(rng: &mut Rng) -> ([T; 9], Rotation3<T>) {
    let (r, p, y) = (
        rng.symmetric() * 3.0,
        rng.symmetric() * 1.5,
        rng.symmetric() * 3.0,
    );
    let m = Rotation3::from_euler_angles(r, p, y)
        .into_inner()
        .map(T::of_f64);
    let rows = [
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 0)],
        m[(2, 1)],
        m[(2, 2)],
    ];
    (rows, Rotation3::from_matrix_unchecked(m))
}

/// A random arm config of `kind` and the same arm built by the library.
fn arm_pair<T: Real + Default>(kind: u32, rng: &mut Rng) -> (hitl_arm_config<T>, Arm3<T>) {
    let mut d = || t::<T>(rng.range(0.1, 0.5));
    let dims = [d(), d(), d()];
    let joint = |kind, d: &mut dyn FnMut() -> T| hitl_dh_joint {
        kind,
        a: d(),
        alpha: d(),
        d: d(),
        theta: d(),
        offset: d(),
    };
    let dh = [
        joint(HITL_JOINT_REVOLUTE, &mut d),
        joint(HITL_JOINT_PRISMATIC, &mut d),
        joint(HITL_JOINT_REVOLUTE, &mut d),
    ];
    let tool = [d(), d(), d()];
    let base_position = [d(), d(), d()];
    let (base_rotation, rot) = rotation::<T>(rng);
    let v = |a: [T; 3]| Vector3::new(a[0], a[1], a[2]);
    let kin = match kind {
        HITL_ARM_ELBOW => Kinematics::Elbow(ElbowDims {
            d1: dims[0],
            a2: dims[1],
            a3: dims[2],
        }),
        HITL_ARM_SCARA => Kinematics::Scara(ScaraDims {
            d1: dims[0],
            a1: dims[1],
            a2: dims[2],
        }),
        HITL_ARM_SPHERICAL => Kinematics::Spherical(SphericalDims {
            d1: dims[0],
            d2: dims[1],
        }),
        HITL_ARM_CYLINDRICAL => Kinematics::Cylindrical(CylindricalDims { d1: dims[0] }),
        HITL_ARM_CARTESIAN => Kinematics::Cartesian(CartesianDims { offset: v(dims) }),
        _ => {
            let j = |c: &hitl_dh_joint<T>| match c.kind {
                HITL_JOINT_REVOLUTE => DhJoint::Revolute {
                    a: c.a,
                    alpha: c.alpha,
                    d: c.d,
                    offset: c.offset,
                },
                _ => DhJoint::Prismatic {
                    a: c.a,
                    alpha: c.alpha,
                    theta: c.theta,
                    offset: c.offset,
                },
            };
            let chain = DhChain::try_new(
                DhConvention::Modified,
                [j(&dh[0]), j(&dh[1]), j(&dh[2])],
                v(tool),
            );
            Kinematics::Dh(chain.expect("a finite table"))
        }
    };
    let mut h = Matrix4::identity();
    h.fixed_view_mut::<3, 3>(0, 0).copy_from(rot.matrix());
    h.fixed_view_mut::<3, 1>(0, 3).copy_from(&v(base_position));
    let arm = Arm3::try_from_homogeneous(kin, &h, JointLimits::unbounded()).expect("a valid arm");
    let inf = t::<T>(f64::INFINITY);
    let cfg = hitl_arm_config {
        kind,
        dims,
        dh_convention: HITL_DH_MODIFIED,
        dh,
        tool,
        base_position,
        base_rotation,
        q_min: [-inf; 3],
        q_max: [inf; 3],
        rate_max: [inf; 3],
    };
    (cfg, arm)
}

/// `hitl_arm_fk_jacobian` gives the library's FK and Jacobian, bit for
/// bit, for every arm kind, with `J` row-major.
fn fk_jacobian_matches_the_library<T: Abi>() {
    let mut rng = Rng(19);
    let mut s = Storage::new();
    for kind in [
        HITL_ARM_ELBOW,
        HITL_ARM_SCARA,
        HITL_ARM_SPHERICAL,
        HITL_ARM_CYLINDRICAL,
        HITL_ARM_CARTESIAN,
        HITL_ARM_DH,
    ] {
        for _ in 0..20 {
            let (cfg, arm) = arm_pair::<T>(kind, &mut rng);
            let mut handle = null_mut();
            // SAFETY: valid pointers; the storage outlives the arm.
            let st = unsafe { T::arm_init(s.at(0), T::ARM.0, &cfg, &mut handle, null_mut()) };
            assert_eq!(st, hitl_status::HITL_OK, "kind {kind}");
            let q = [
                t::<T>(rng.symmetric() * 3.0),
                t(rng.range(0.05, 0.4)),
                t(rng.symmetric() * 3.0),
            ];
            let (mut p, mut j) = ([T::zero(); 3], [T::zero(); 9]);
            // SAFETY: `handle` is a live arm; 3, 3 and 9 values.
            let st = unsafe { T::fk_jacobian(handle, q.as_ptr(), p.as_mut_ptr(), j.as_mut_ptr()) };
            assert_eq!(st, hitl_status::HITL_OK);
            let (x, jac) = arm.fk_jacobian(&Vector3::new(q[0], q[1], q[2]));
            assert_eq!(p, [x.x, x.y, x.z], "kind {kind}");
            for r in 0..3 {
                for c in 0..3 {
                    assert_eq!(j[3 * r + c], jac[(r, c)], "kind {kind}, J[{r}][{c}]");
                }
            }
        }
    }
    // SAFETY: null pointers, which the function must refuse.
    let st = unsafe { T::fk_jacobian(null(), null(), null_mut(), null_mut()) };
    assert_eq!(st, hitl_status::HITL_ERR_NULL);
}

/// The tetrahedron `K4` of edge lengths near 0.3 m, as a C config and as
/// the library's formation.
fn tetrahedron<T: Real + Default>(
    rng: &mut Rng,
) -> (
    hitl_formation_config<T>,
    Formation<T, 6, 15>,
    [Vector3<T>; 4],
) {
    let x: [Vector3<T>; 4] = core::array::from_fn(|i| {
        let corner = [
            [0.0, 0.0, 0.0],
            [0.3, 0.0, 0.0],
            [0.15, 0.26, 0.0],
            [0.15, 0.09, 0.25],
        ][i];
        Vector3::new(
            t(corner[0] + 0.02 * rng.symmetric()),
            t(corner[1] + 0.02 * rng.symmetric()),
            t(corner[2] + 0.02 * rng.symmetric()),
        )
    });
    let mut c = hitl_formation_config::<T> {
        agent_count: 4,
        edge_count: 6,
        shape: HITL_SHAPE_REFERENCE,
        ..Default::default()
    };
    let graph = Graph::<6, 15>::complete(4).expect("K4");
    for (k, e) in graph.edges().iter().enumerate() {
        c.edges[k] = [e.i as u32, e.j as u32];
    }
    for (r, p) in c.reference.iter_mut().zip(&x) {
        *r = [p.x, p.y, p.z];
    }
    (
        c,
        Formation::from_reference(graph, &x).expect("a tetrahedron"),
        x,
    )
}

/// `hitl_law_compute` gives laws (6) and (9) of the library, bit for bit,
/// on random positions and velocities around a tetrahedron, leader 0.
fn laws_match_the_library<T: Abi>() {
    let mut rng = Rng(9);
    let mut s = Storage::new();
    for kind in [HITL_LAW_GRADIENT, HITL_LAW_MODIFIED] {
        let (fcfg, shape, x0) = tetrahedron::<T>(&mut rng);
        let delta: [T; HITL_MAX_EDGES] = core::array::from_fn(|_| t(rng.range(1.0, 50.0)));
        let eta: [T; HITL_MAX_EDGES] = core::array::from_fn(|_| t(rng.range(0.0, 5.0)));
        let lcfg = hitl_law_config::<T> {
            kind,
            delta,
            eta,
            rate_source: HITL_RATE_MEASURED,
            leader_count: 1,
            ..Default::default()
        };
        let mut law = null_mut();
        // SAFETY: valid pointers; the storage outlives the law.
        let st = unsafe { T::law_init(s.at(0), T::LAW.0, &fcfg, &lcfg, &mut law, null_mut()) };
        assert_eq!(st, hitl_status::HITL_OK);
        let gradient = GradientLaw::try_new(shape.clone(), &delta[..6])
            .and_then(|l| l.with_leaders(&[0]))
            .expect("law (6)");
        let modified = ModifiedLaw::try_new(shape, &delta[..6], &eta[..6], RateSource::Measured)
            .and_then(|l| l.with_leaders(&[0]))
            .expect("law (9)");
        for _ in 0..20 {
            let x: [Vector3<T>; 4] = x0.map(|p| {
                p + Vector3::new(
                    t(0.03 * rng.symmetric()),
                    t(0.03 * rng.symmetric()),
                    t(0.03 * rng.symmetric()),
                )
            });
            let v: [Vector3<T>; 4] = core::array::from_fn(|_| {
                Vector3::new(t(rng.symmetric()), t(rng.symmetric()), t(rng.symmetric()))
            });
            let mut want = [Vector3::zeros(); 4];
            let input = LawInput::with_velocities(&x, &v);
            let r = if kind == HITL_LAW_GRADIENT {
                gradient.compute(&mut (), input, &mut want).map(|_| ())
            } else {
                modified
                    .compute(&mut modified.new_state(), input, &mut want)
                    .map(|_| ())
            };
            r.expect("the library's law");
            let flat =
                |a: &[Vector3<T>; 4]| a.iter().flat_map(|p| [p.x, p.y, p.z]).collect::<Vec<T>>();
            let mut u = vec![t::<T>(f64::NAN); 12];
            // SAFETY: `law` is live; 12 values each.
            let st = unsafe {
                T::law_compute(
                    law,
                    flat(&x).as_ptr(),
                    flat(&v).as_ptr(),
                    4,
                    u.as_mut_ptr(),
                    null_mut(),
                )
            };
            assert_eq!(st, hitl_status::HITL_OK);
            assert_eq!(u, flat(&want), "law {kind}");
        }
        // Three positions for four agents: the library's refusal, named.
        let mut d = empty_detail();
        let u = &mut [T::zero(); 9];
        // SAFETY: as above, 9 values each.
        let st = unsafe { T::law_compute(law, u.as_ptr(), u.as_ptr(), 3, u.as_mut_ptr(), &mut d) };
        assert_eq!(
            (st, shown(&d).0.as_str()),
            (hitl_status::HITL_ERR_LAW, "law")
        );
        // Law (9) measures ė: velocities may not be missing; law (6) does
        // not read them.
        let x = [T::zero(); 12];
        let mut u = [T::zero(); 12];
        // SAFETY: as above, 12 values each; null velocities.
        let st = unsafe { T::law_compute(law, x.as_ptr(), null(), 4, u.as_mut_ptr(), null_mut()) };
        let expected = if kind == HITL_LAW_GRADIENT {
            hitl_status::HITL_OK
        } else {
            hitl_status::HITL_ERR_LAW
        };
        assert_eq!(st, expected, "law {kind}");
    }
}

/// Every status and fault has a static message, distinct from the others,
/// and unknown codes have one too.
#[test]
fn every_code_has_its_message() {
    let text = |p: *const core::ffi::c_char| {
        assert!(!p.is_null());
        // SAFETY: the functions return static NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    };
    let statuses: Vec<String> = (0..=15).map(|c| text(hitl_error_message(c))).collect();
    let faults: Vec<String> = (0..=12).map(|c| text(hitl_fault_message(c))).collect();
    for list in [&statuses, &faults] {
        for (i, a) in list.iter().enumerate() {
            assert!(!a.is_empty());
            assert!(list[i + 1..].iter().all(|b| b != a), "{a:?} twice");
        }
    }
    assert_eq!(statuses[15], "unknown status");
    assert_eq!(faults[12], "unknown fault");
}

/// A loop under law (6) ticks as the library's loop of
/// `PaperConfig::gradient_law`, bit for bit, with followers integrating
/// their commands.
fn gradient_loop_matches_the_library<T: Abi>() {
    let mut cfg = paper::<T>();
    cfg.law.kind = HITL_LAW_GRADIENT;
    let (st, d, _s, lp) = init_loop(&cfg);
    assert_eq!(st, hitl_status::HITL_OK, "{:?}", shown(&d));
    let paper = hitl_workloads::PaperConfig::<T>::paper();
    let hitl = paper
        .hitl(paper.gradient_law().expect("law (6)"))
        .expect("the loop");
    let mut state = hitl.new_state();
    let mut q = Q.map(|a| a.map(t::<T>));
    let mut out = hitl_output::<T>::default();
    for _ in 0..50 {
        let v = |a: [T; 3]| Vector3::new(a[0], a[1], a[2]);
        let readings = [
            hitl_formation::hitl::FollowerReading::fresh(v(q[1])),
            hitl_formation::hitl::FollowerReading::fresh(v(q[2])),
        ];
        let want = hitl.tick(
            &mut state,
            &hitl_formation::hitl::HitlInput {
                q_master: v(q[0]),
                qd_master: Vector3::zeros(),
                master_age: 0,
                followers: &readings,
            },
        );
        let mut i = input::<T>([[0.0; 3]; 3]);
        i.q_master = q[0];
        i.followers[0].q = q[1];
        i.followers[1].q = q[2];
        // SAFETY: `lp` is a live loop; `i` and `out` are valid.
        let st = unsafe { T::loop_tick(lp, &i, &mut out) };
        assert_eq!(st, hitl_status::HITL_OK);
        for a in 0..3 {
            let r = want.follower_rates[a];
            assert_eq!(out.follower_rates[a], [r.x, r.y, r.z]);
        }
        let f = want.force;
        assert_eq!(
            (out.force, out.potential),
            ([f.x, f.y, f.z], want.potential)
        );
        for (qj, rate) in q.iter_mut().zip(&out.follower_rates).skip(1) {
            for (x, r) in qj.iter_mut().zip(rate) {
                *x += *r * t(1e-3);
            }
        }
    }
    assert!(out.follower_rates[1].iter().any(|v| *v != T::zero()));
}

for_both_floats!(gradient_loop_matches_the_library);
