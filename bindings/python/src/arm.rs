//! 3-DOF arms: the closed-form presets and DH chains, with FK and the
//! position Jacobian on stacks of joint vectors.

use hitl_formation::arm::{
    Arm3, CartesianDims, CylindricalDims, DhChain, DhConvention, DhJoint, ElbowDims, JointKind,
    JointLimits, Kinematics, ScaraDims, SphericalDims, isometry_from_homogeneous,
};
use hitl_workloads::PaperConfig;
use nalgebra::{Isometry3, Matrix4, Translation3, UnitQuaternion, Vector3};
use numpy::{PyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::arrays::{Array, Shape, array, floats, rows, values, vec3, vec3s};
use crate::error::{arg, lib};

/// A 3-DOF arm: kinematics, base pose and joint limits. Joint values are
/// rad (revolute) or m (prismatic); positions in m, in the world frame.
#[pyclass(module = "hitl_formation", frozen, from_py_object)]
#[derive(Clone)]
pub(crate) struct Arm {
    pub(crate) inner: Arm3<f64>,
}

/// The base pose from `None` (identity), a `(3,)` translation (m) or a
/// `(4, 4)` homogeneous matrix.
fn base_pose(base: Option<&Bound<'_, PyAny>>) -> PyResult<Isometry3<f64>> {
    let Some(b) = base else {
        return Ok(Isometry3::identity());
    };
    let a = floats(b)?;
    let v = values(&a)?;
    match a.shape() {
        [3] => Ok(Isometry3::from_parts(
            Translation3::new(v[0], v[1], v[2]),
            UnitQuaternion::identity(),
        )),
        [4, 4] => isometry_from_homogeneous(&Matrix4::from_row_slice(v)).map_err(lib),
        s => Err(arg(
            "base",
            format_args!(
                "must be a (3,) translation or a (4, 4) homogeneous matrix, got shape {}",
                Shape(s)
            ),
        )),
    }
}

/// Joint limits from optional `(3,)` lower and upper positions and rates
/// (unbounded where not given).
fn limits(
    lo: Option<&Bound<'_, PyAny>>,
    hi: Option<&Bound<'_, PyAny>>,
    rate: Option<&Bound<'_, PyAny>>,
) -> PyResult<JointLimits<f64>> {
    let u = JointLimits::<f64>::unbounded();
    let or =
        |o: Option<&Bound<'_, PyAny>>, name, d: Vector3<f64>| o.map_or(Ok(d), |o| vec3(name, o));
    JointLimits::try_new(
        or(lo, "lo", u.lo)?,
        or(hi, "hi", u.hi)?,
        or(rate, "rate", u.rate)?,
    )
    .map_err(lib)
}

/// The arm of `kin` with the keyword arguments every constructor takes.
fn arm(
    kin: Kinematics<f64>,
    base: Option<&Bound<'_, PyAny>>,
    lo: Option<&Bound<'_, PyAny>>,
    hi: Option<&Bound<'_, PyAny>>,
    rate: Option<&Bound<'_, PyAny>>,
) -> PyResult<Arm> {
    let inner = Arm3::try_new(kin, base_pose(base)?, limits(lo, hi, rate)?).map_err(lib)?;
    Ok(Arm { inner })
}

/// The joint kinds of a string of `R` and `P`, base outwards.
fn kinds(s: &str) -> PyResult<[JointKind; 3]> {
    let mut out = [JointKind::Revolute; 3];
    let chars: Vec<char> = s.chars().collect();
    if chars.len() != 3 {
        return Err(arg(
            "kinds",
            format_args!("must be three of 'R' and 'P', got {s:?}"),
        ));
    }
    for (o, c) in out.iter_mut().zip(chars) {
        *o = match c {
            'R' | 'r' => JointKind::Revolute,
            'P' | 'p' => JointKind::Prismatic,
            _ => {
                return Err(arg(
                    "kinds",
                    format_args!("must be three of 'R' and 'P', got {s:?}"),
                ));
            }
        };
    }
    Ok(out)
}

#[pymethods]
impl Arm {
    /// Anthropomorphic RRR arm: shoulder height `d1`, links `a2`, `a3` (m).
    #[staticmethod]
    #[pyo3(signature = (d1, a2, a3, *, base = None, lo = None, hi = None, rate = None))]
    fn elbow(
        d1: f64,
        a2: f64,
        a3: f64,
        base: Option<&Bound<'_, PyAny>>,
        lo: Option<&Bound<'_, PyAny>>,
        hi: Option<&Bound<'_, PyAny>>,
        rate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        arm(
            Kinematics::Elbow(ElbowDims { d1, a2, a3 }),
            base,
            lo,
            hi,
            rate,
        )
    }

    /// SCARA RRP arm: plane height `d1`, links `a1`, `a2` (m); `q3` lowers
    /// the tool.
    #[staticmethod]
    #[pyo3(signature = (d1, a1, a2, *, base = None, lo = None, hi = None, rate = None))]
    fn scara(
        d1: f64,
        a1: f64,
        a2: f64,
        base: Option<&Bound<'_, PyAny>>,
        lo: Option<&Bound<'_, PyAny>>,
        hi: Option<&Bound<'_, PyAny>>,
        rate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        arm(
            Kinematics::Scara(ScaraDims { d1, a1, a2 }),
            base,
            lo,
            hi,
            rate,
        )
    }

    /// Spherical (Stanford) RRP arm: shoulder height `d1`, lateral offset
    /// `d2` (m); `q3` the radial extension.
    #[staticmethod]
    #[pyo3(signature = (d1, d2, *, base = None, lo = None, hi = None, rate = None))]
    fn spherical(
        d1: f64,
        d2: f64,
        base: Option<&Bound<'_, PyAny>>,
        lo: Option<&Bound<'_, PyAny>>,
        hi: Option<&Bound<'_, PyAny>>,
        rate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        arm(
            Kinematics::Spherical(SphericalDims { d1, d2 }),
            base,
            lo,
            hi,
            rate,
        )
    }

    /// Cylindrical RPP arm: column base height `d1` (m).
    #[staticmethod]
    #[pyo3(signature = (d1, *, base = None, lo = None, hi = None, rate = None))]
    fn cylindrical(
        d1: f64,
        base: Option<&Bound<'_, PyAny>>,
        lo: Option<&Bound<'_, PyAny>>,
        hi: Option<&Bound<'_, PyAny>>,
        rate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        arm(
            Kinematics::Cylindrical(CylindricalDims { d1 }),
            base,
            lo,
            hi,
            rate,
        )
    }

    /// Cartesian PPP gantry: `p = offset + (q3, q2, q1)` (m).
    #[staticmethod]
    #[pyo3(signature = (offset = None, *, base = None, lo = None, hi = None, rate = None))]
    fn cartesian(
        offset: Option<&Bound<'_, PyAny>>,
        base: Option<&Bound<'_, PyAny>>,
        lo: Option<&Bound<'_, PyAny>>,
        hi: Option<&Bound<'_, PyAny>>,
        rate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let offset = offset.map_or(Ok(Vector3::zeros()), |o| vec3("offset", o))?;
        arm(
            Kinematics::Cartesian(CartesianDims { offset }),
            base,
            lo,
            hi,
            rate,
        )
    }

    /// A general chain from its DH table, `(3, 4)` rows `(a, alpha, d,
    /// theta)` (m, rad) base outwards, with `kinds` (`"RRP"`, ...): a
    /// revolute joint's `theta` and a prismatic joint's `d` are the offsets
    /// added to `q`. `convention`: `"standard"` or `"modified"` (Craig);
    /// `tool`: the tool point in frame 3 (m).
    #[staticmethod]
    #[pyo3(signature = (table, kinds, convention = "standard", tool = None, *, base = None, lo = None, hi = None, rate = None))]
    #[allow(clippy::too_many_arguments)]
    fn dh(
        table: &Bound<'_, PyAny>,
        kinds: &str,
        convention: &str,
        tool: Option<&Bound<'_, PyAny>>,
        base: Option<&Bound<'_, PyAny>>,
        lo: Option<&Bound<'_, PyAny>>,
        hi: Option<&Bound<'_, PyAny>>,
        rate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let conv = match convention {
            "standard" => DhConvention::Standard,
            "modified" => DhConvention::Modified,
            c => {
                return Err(arg(
                    "convention",
                    format_args!("must be \"standard\" or \"modified\", got {c:?}"),
                ));
            }
        };
        let t = floats(table)?;
        if t.shape() != [3, 4] {
            return Err(arg(
                "table",
                format_args!("must have shape (3, 4), got {}", Shape(t.shape())),
            ));
        }
        let v = values(&t)?;
        let k = self::kinds(kinds)?;
        let joints = [0, 1, 2].map(|i| {
            let [a, alpha, d, theta] = [v[4 * i], v[4 * i + 1], v[4 * i + 2], v[4 * i + 3]];
            match k[i] {
                JointKind::Revolute => DhJoint::Revolute {
                    a,
                    alpha,
                    d,
                    offset: theta,
                },
                JointKind::Prismatic => DhJoint::Prismatic {
                    a,
                    alpha,
                    theta,
                    offset: d,
                },
            }
        });
        let tool = tool.map_or(Ok(Vector3::zeros()), |o| vec3("tool", o))?;
        let chain = DhChain::try_new(conv, joints, tool).map_err(lib)?;
        arm(Kinematics::Dh(chain), base, lo, hi, rate)
    }

    /// The paper's three elbow arms: the master and the two followers.
    #[staticmethod]
    fn paper_arms() -> PyResult<(Self, (Self, Self))> {
        let c = PaperConfig::<f64>::paper();
        let [f1, f2] = c.followers().map_err(lib)?;
        Ok((
            Self {
                inner: c.master().map_err(lib)?,
            },
            (Self { inner: f1 }, Self { inner: f2 }),
        ))
    }

    /// The tool point `p(q)` (m): `q` of shape `(3,)` gives `(3,)`, `(m, 3)`
    /// gives `(m, 3)`.
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (batch, qs) = joints(q)?;
        let out = qs
            .iter()
            .flat_map(|q| <[f64; 3]>::from(self.inner.fk(q)))
            .collect();
        array(py, &shape(batch, &[3]), out)
    }

    /// The position Jacobian `J(q) = ∂p/∂q` (m/rad or m/m): `(3, 3)` or
    /// `(m, 3, 3)`.
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (batch, qs) = joints(q)?;
        let out = qs
            .iter()
            .flat_map(|q| rows(&self.inner.jacobian(q)))
            .collect();
        array(py, &shape(batch, &[3, 3]), out)
    }

    /// `(p(q), J(q))` from one evaluation: the shapes of `fk` and
    /// `jacobian`.
    fn fk_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<(Array<'py>, Array<'py>)> {
        let (batch, qs) = joints(q)?;
        let mut p = Vec::with_capacity(3 * qs.len());
        let mut j = Vec::with_capacity(9 * qs.len());
        for q in &qs {
            let (pk, jk) = self.inner.fk_jacobian(q);
            p.extend_from_slice(pk.as_slice());
            j.extend_from_slice(&rows(&jk));
        }
        Ok((
            array(py, &shape(batch, &[3]), p)?,
            array(py, &shape(batch, &[3, 3]), j)?,
        ))
    }

    /// The joint vector reaching `target` (m) nearest `q_ref`, by the
    /// closed-form inverse kinematics.
    fn ik_nearest<'py>(
        &self,
        py: Python<'py>,
        target: &Bound<'py, PyAny>,
        q_ref: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = self
            .inner
            .ik_nearest(&vec3("target", target)?, &vec3("q_ref", q_ref)?)
            .map_err(lib)?;
        array(py, &[3], q.as_slice().to_vec())
    }

    /// The DH table of the kinematics (presets included): `(table, kinds,
    /// convention, tool)` as `Arm.dh` takes them.
    fn dh_table<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Array<'py>, String, &'static str, Array<'py>)> {
        let c = self.inner.kinematics().to_dh();
        let mut t = Vec::with_capacity(12);
        let mut k = String::new();
        for j in c.joints() {
            match *j {
                DhJoint::Revolute {
                    a,
                    alpha,
                    d,
                    offset,
                } => {
                    t.extend([a, alpha, d, offset]);
                    k.push('R');
                }
                DhJoint::Prismatic {
                    a,
                    alpha,
                    theta,
                    offset,
                } => {
                    t.extend([a, alpha, offset, theta]);
                    k.push('P');
                }
            }
        }
        let conv = match c.convention() {
            DhConvention::Standard => "standard",
            DhConvention::Modified => "modified",
        };
        Ok((
            array(py, &[3, 4], t)?,
            k,
            conv,
            array(py, &[3], c.tool().as_slice().to_vec())?,
        ))
    }

    /// The same arm evaluated by the general DH product (for cross-checks).
    fn as_dh(&self) -> Self {
        Self {
            inner: self.inner.as_dh(),
        }
    }

    /// An upper bound on the distance from the base to the tool (m).
    #[getter]
    fn reach(&self) -> f64 {
        self.inner.reach()
    }
}

/// Joint vectors from `(3,)` or `(m, 3)`.
fn joints(q: &Bound<'_, PyAny>) -> PyResult<(Option<usize>, Vec<Vector3<f64>>)> {
    vec3s("q", &floats(q)?)
}

/// The output shape `per` per joint vector, with the batch axis if any.
fn shape(batch: Option<usize>, per: &[usize]) -> Vec<usize> {
    batch.into_iter().chain(per.iter().copied()).collect()
}
