// Pinocchio's FK + frame Jacobian of the elbow arm, counted by
// `cargo xtask count-peers` under callgrind the same way as the Rust
// harnesses (`--toggle-collect=count_peers::measure*`).
//
//   fkj-pinocchio REFERENCE WORKLOAD [ITERS]
//
// REFERENCE is the text of `count-peers --reference`: the elbow's
// dimensions and base pose, and the joint pool of the host workload
// `fkj/elbow/f64` with hitl-formation's FK+J of each joint vector. The
// harness builds the same arm as a Pinocchio model (three revolute joints
// about z: the base pose, then Tz(d1) Rx(pi/2), then Tx(a2); the tool an
// operational frame at Tx(a3) on joint 3: the standard DH table of
// docs/design.md#arms), checks Pinocchio's position and positional Jacobian
// against ours on every joint vector (within 1e-12, as the Rust peers),
// then calls FK+J ITERS times inside `count_peers::measure` and prints
// "WORKLOAD ITERS 1 call".
//
// FK+J is one `computeFrameJacobian(..., LOCAL_WORLD_ALIGNED, J)`: it runs
// the forward kinematics along the tool's support, sets the tool's world
// placement `data.oMf[tool]` and the 6x3 Jacobian whose first three rows
// are d p_world / dq in world axes (ours, m/rad). Pinocchio's fastest path
// for one frame's position and Jacobian.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/multibody.hpp>

namespace count_peers {

using pinocchio::SE3;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

constexpr const char *WORKLOAD = "fkj/elbow/f64/pinocchio";
constexpr double TOL = 1e-12;

// One joint vector and our FK+J of it.
struct Sample {
  Eigen::VectorXd q;
  Vec3 p;
  Mat3 j;
};

struct Reference {
  double d1 = 0, a2 = 0, a3 = 0;
  SE3 base = SE3::Identity();
  std::vector<Sample> samples;
};

// Reads `count-peers --reference`; exits with a message on malformed text.
Reference read_reference(const char *path) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "fkj-pinocchio: cannot read %s\n", path);
    std::exit(1);
  }
  Reference r;
  std::string line;
  bool arm = false, base = false;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "elbow") {
      arm = static_cast<bool>(s >> r.d1 >> r.a2 >> r.a3);
    } else if (tag == "base") {
      Vec3 t;
      Mat3 rot;
      base = static_cast<bool>(s >> t.x() >> t.y() >> t.z());
      for (int k = 0; k < 9 && base; ++k)
        base = static_cast<bool>(s >> rot(k / 3, k % 3));
      r.base = SE3(rot, t);
    } else if (tag == "sample") {
      Sample x{Eigen::VectorXd(3), Vec3(), Mat3()};
      bool ok = static_cast<bool>(s >> x.q[0] >> x.q[1] >> x.q[2] >> x.p.x() >> x.p.y() >> x.p.z());
      for (int k = 0; k < 9 && ok; ++k)
        ok = static_cast<bool>(s >> x.j(k / 3, k % 3));
      if (!ok) {
        std::fprintf(stderr, "fkj-pinocchio: malformed line: %s\n", line.c_str());
        std::exit(1);
      }
      r.samples.push_back(x);
    }
  }
  if (!arm || !base || r.samples.empty()) {
    std::fprintf(stderr, "fkj-pinocchio: %s lacks the arm, the base or the samples\n", path);
    std::exit(1);
  }
  return r;
}

struct Elbow {
  pinocchio::Model model;
  pinocchio::FrameIndex tool = 0;
};

// The elbow as a Pinocchio model: the standard DH table of ElbowDims::dh.
Elbow build(const Reference &r) {
  Elbow e;
  const pinocchio::JointModelRZ rz;
  const Mat3 rx90 = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()).toRotationMatrix();
  auto j1 = e.model.addJoint(0, rz, r.base, "q1");
  auto j2 = e.model.addJoint(j1, rz, SE3(rx90, Vec3(0, 0, r.d1)), "q2");
  auto j3 = e.model.addJoint(j2, rz, SE3(Mat3::Identity(), Vec3(r.a2, 0, 0)), "q3");
  e.tool = e.model.addFrame(
      pinocchio::Frame("tool", j3, SE3(Mat3::Identity(), Vec3(r.a3, 0, 0)), pinocchio::OP_FRAME));
  return e;
}

// Keeps the compiler from dropping a result nobody reads (the C++ side of
// Rust's `black_box`).
template <class T> inline void black_box(const T &v) { asm volatile("" : : "g"(&v) : "memory"); }

// FK+J of joint vector `q`: the tool position, world frame, m, and the
// positional rows of the tool's Jacobian, world axes, m/rad.
inline void fk_jacobian(const Elbow &e, pinocchio::Data &d, const Eigen::VectorXd &q,
                        pinocchio::Data::Matrix6x &jac) {
  pinocchio::computeFrameJacobian(e.model, d, q, e.tool, pinocchio::LOCAL_WORLD_ALIGNED, jac);
}

// The counted region: `iters` calls, as `count_host::measure` in Rust.
__attribute__((noinline)) void measure(std::size_t iters, const Elbow &e, pinocchio::Data &d,
                                       const std::vector<Sample> &pool,
                                       pinocchio::Data::Matrix6x &jac) {
  for (std::size_t i = 0; i < iters; ++i) {
    std::size_t k = i;
    black_box(k);
    fk_jacobian(e, d, pool[k % pool.size()].q, jac);
    black_box(d.oMf[e.tool].translation());
    black_box(jac);
  }
}

// The largest difference between Pinocchio's FK+J and ours on the pool;
// infinite when an entry is not finite.
double max_diff(const Elbow &e, pinocchio::Data &d, const std::vector<Sample> &pool,
                pinocchio::Data::Matrix6x &jac) {
  double worst = 0;
  for (const Sample &s : pool) {
    fk_jacobian(e, d, s.q, jac);
    const Vec3 dp = d.oMf[e.tool].translation() - s.p;
    const Mat3 dj = jac.topRows<3>() - s.j;
    if (!dp.allFinite() || !dj.allFinite())
      return INFINITY;
    worst = std::max({worst, dp.cwiseAbs().maxCoeff(), dj.cwiseAbs().maxCoeff()});
  }
  return worst;
}

} // namespace count_peers

int main(int argc, char **argv) {
  using namespace count_peers;
  if (argc < 3 || std::string(argv[2]) != WORKLOAD) {
    std::fprintf(stderr, "usage: fkj-pinocchio REFERENCE %s [ITERS]\n", WORKLOAD);
    return 1;
  }
  long iters = argc > 3 ? std::strtol(argv[3], nullptr, 10) : 10000;
  if (iters <= 0) {
    std::fprintf(stderr, "fkj-pinocchio: ITERS must be a positive integer\n");
    return 1;
  }
  const Reference r = read_reference(argv[1]);
  const Elbow e = build(r);
  pinocchio::Data d(e.model);
  // computeFrameJacobian writes only the columns of the tool's support
  // (here all three); the rest must start at zero.
  pinocchio::Data::Matrix6x jac = pinocchio::Data::Matrix6x::Zero(6, e.model.nv);
  const double diff = max_diff(e, d, r.samples, jac);
  if (!(diff <= TOL)) {
    std::fprintf(stderr, "fkj-pinocchio: Pinocchio differs from ours by %g\n", diff);
    return 1;
  }
  measure(static_cast<std::size_t>(iters), e, d, r.samples, jac);
  std::printf("%s %ld 1 call\n", WORKLOAD, iters);
  return 0;
}
