//! The elbow arm as a `k` serial chain.

use hitl_workloads::seeded::{ELBOW, base};
use k::nalgebra as kna;

/// A `k` serial chain of the elbow arm and its tool node (whose world
/// transform `k` caches while computing the Jacobian).
pub struct Elbow<T: kna::RealField> {
    chain: k::SerialChain<T>,
    tool: k::Node<T>,
}

/// The elbow arm of [`ELBOW`] on [`base`] as a `k` chain, in the scalar
/// `T` (`conv` maps an `f64` into it): joint 1 about `z0` after the base
/// pose, joint 2 about `z1` after `Tz(d1) Rx(π/2)`, joint 3 about `z2`
/// after `Tx(a2)`, and a fixed tool frame at `Tx(a3)`.
pub fn elbow<T: kna::RealField + Copy + k::SubsetOf<f64>>(conv: impl Fn(f64) -> T) -> Elbow<T> {
    let (d1, a2, a3) = ELBOW;
    let b = base::<f64>();
    let (t, r) = (b.translation.vector, b.rotation.quaternion().coords);
    let base = kna::Isometry3::from_parts(
        kna::Translation3::new(conv(t.x), conv(t.y), conv(t.z)),
        kna::Unit::new_normalize(kna::Quaternion::new(
            conv(r.w),
            conv(r.x),
            conv(r.y),
            conv(r.z),
        )),
    );
    let z = kna::Vector3::z_axis();
    let rot = |axis: kna::Unit<kna::Vector3<T>>| k::JointType::Rotational { axis };
    let j1 = k::NodeBuilder::new()
        .name("q1")
        .joint_type(rot(z))
        .origin(base)
        .into_node();
    let j2 = k::NodeBuilder::new()
        .name("q2")
        .joint_type(rot(z))
        .origin(kna::Isometry3::new(
            kna::Vector3::new(conv(0.0), conv(0.0), conv(d1)),
            kna::Vector3::new(conv(core::f64::consts::FRAC_PI_2), conv(0.0), conv(0.0)),
        ))
        .into_node();
    let j3 = k::NodeBuilder::new()
        .name("q3")
        .joint_type(rot(z))
        .translation(kna::Translation3::new(conv(a2), conv(0.0), conv(0.0)))
        .into_node();
    let tool = k::NodeBuilder::new()
        .name("tool")
        .joint_type(k::JointType::Fixed)
        .translation(kna::Translation3::new(conv(a3), conv(0.0), conv(0.0)))
        .into_node();
    k::connect![j1 => j2 => j3 => tool];
    Elbow {
        chain: k::SerialChain::from_end(&tool),
        tool,
    }
}

impl<T: kna::RealField + Copy + k::SubsetOf<f64>> Elbow<T> {
    /// Tool position (world frame, m) and the 3×3 positional block of
    /// `k`'s 6×3 geometric Jacobian (m/rad), row-major, for joint vector
    /// `q` (rad).
    #[inline]
    pub fn fk_jacobian(&self, q: &[T; 3]) -> ([T; 3], [[T; 3]; 3]) {
        self.chain.set_joint_positions_unchecked(q);
        let j = k::jacobian(&self.chain);
        // `k::jacobian` has just updated every node's world transform.
        let p = self
            .tool
            .world_transform()
            .map_or([kna::convert(f64::NAN); 3], |w| {
                let v = w.translation.vector;
                [v.x, v.y, v.z]
            });
        (
            p,
            core::array::from_fn(|r| core::array::from_fn(|c| j[(r, c)])),
        )
    }
}
