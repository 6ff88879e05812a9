// The `panda_pose/rg` step written on Pinocchio 4.1 and fixed-size Eigen, as a Pinocchio user
// would write it, timed beside `cargo bench --bench steps` (benches/README.md, "The step against
// its peers"). Not in CI; `benches/pinocchio/run.sh` makes its venv, builds and runs it.
//
// The step, the same equations as `rg_core::resolver::ReducedGradient` on the same input (the
// benches' posture, a 0.1 mm / 0.1 mrad target, α = 0.01, H1): forward kinematics and the
// flange's Jacobian in the base frame (one pass), the pose error, H1's gradient (eq 25), the
// basic block's LU, `J_R = J_a⁻¹ J_b` and the reduced gradient (eqs 10–11), `dq_a` (eq 12),
// then the correction: forward kinematics at `q̃` and `J_a⁻¹ ẽ` (eqs 14–15). The basis is fixed
// (joint 3 free), which favours this peer: ours checks the max-volume swap every step.
//
// It prints the flange's position at the posture in the `steps` bench's format, so the two
// models can be compared digit by digit, and the min and median of 7 loops of 10⁵ steps.
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial.hpp>

#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "../panda_dh.hpp"

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Vector7 = Eigen::Matrix<double, 7, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Matrix67 = Eigen::Matrix<double, 6, 7>;

struct Peer {
  pinocchio::Model model;
  pinocchio::Data data;
  pinocchio::FrameIndex flange;
  Vector7 lower, upper;
  Eigen::Vector3d p_target;
  Eigen::Matrix3d r_target;
  double alpha = 0.01;
  static constexpr int FREE = 2;  // joint 3, 0-based

  // The task error `[p_t − p; log(R_t Rᵀ)]` at the data's flange placement.
  Vector6 error() const {
    const pinocchio::SE3& m = data.oMf[flange];
    Vector6 e;
    e.head<3>() = p_target - m.translation();
    e.tail<3>() = pinocchio::log3(Eigen::Matrix3d(r_target * m.rotation().transpose()));
    return e;
  }

  // One step from `q`: `q^{k+1}`.
  Vector7 step(const Vector7& q) {
    Matrix67 j = Matrix67::Zero();
    pinocchio::computeJointJacobians(model, data, q);
    pinocchio::updateFramePlacement(model, data, flange);
    pinocchio::getFrameJacobian(model, data, flange, pinocchio::LOCAL_WORLD_ALIGNED, j);
    const Vector6 dp = error();
    // H1 (eq 25): H = −Σ ((q_i − mid_i) / range_i)² / (2N), its gradient.
    const Vector7 range = upper - lower;
    const Vector7 grad = -((q - 0.5 * (lower + upper)).array() / (range.array() * range.array())).matrix() / 7.0;
    Matrix6 j_a;
    Vector6 grad_a;
    for (int c = 0, k = 0; c < 7; ++c) {
      if (c == FREE) continue;
      j_a.col(k) = j.col(c);
      grad_a[k] = grad[c];
      ++k;
    }
    const Vector6 j_b = j.col(FREE);
    const Eigen::PartialPivLU<Matrix6> lu(j_a);
    const Vector6 j_r = lu.solve(j_b);                      // J_R = J_a⁻¹ J_b
    const double reduced_gradient = grad[FREE] - j_r.dot(grad_a);  // eq 10
    const double dq_b = alpha * reduced_gradient;           // eq 11
    const Vector6 dq_a = lu.solve(dp - j_b * dq_b);         // eq 12
    Vector7 q_tilde = q;
    q_tilde[FREE] += dq_b;
    for (int c = 0, k = 0; c < 7; ++c) {
      if (c == FREE) continue;
      q_tilde[c] += dq_a[k++];
    }
    pinocchio::forwardKinematics(model, data, q_tilde);      // eq 14: the error at q̃
    pinocchio::updateFramePlacement(model, data, flange);
    const Vector6 correction = lu.solve(error());            // eq 15
    Vector7 next = q_tilde;
    for (int c = 0, k = 0; c < 7; ++c) {
      if (c == FREE) continue;
      next[c] += correction[k++];
    }
    return next;
  }
};

// The Panda as `rg_core::chain::panda()` and the KDL peer build it (`benches/panda_dh.hpp`).
void build_panda(Peer& peer) {
  using namespace panda_dh;
  pinocchio::JointIndex parent = 0;
  for (int i = 0; i < 7; ++i) {
    const pinocchio::SE3 origin =
        pinocchio::SE3(Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX()).toRotationMatrix(),
                       Eigen::Vector3d(a[i], 0, 0)) *
        pinocchio::SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, d[i]));
    parent = peer.model.addJoint(parent, pinocchio::JointModelRZ(), origin, "joint" + std::to_string(i + 1),
                                 Eigen::VectorXd::Constant(1, 1e3), Eigen::VectorXd::Constant(1, 1e3),
                                 Eigen::VectorXd::Constant(1, lower[i]), Eigen::VectorXd::Constant(1, upper[i]));
    peer.lower[i] = lower[i];
    peer.upper[i] = upper[i];
  }
  peer.flange = peer.model.addFrame(pinocchio::Frame(
      "flange", parent, pinocchio::SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, panda_dh::flange_d)),
      pinocchio::OP_FRAME));
  peer.data = pinocchio::Data(peer.model);
}

int main() {
  Peer peer;
  build_panda(peer);
  const Vector7 q(panda_dh::posture);

  pinocchio::forwardKinematics(peer.model, peer.data, q);
  pinocchio::updateFramePlacement(peer.model, peer.data, peer.flange);
  const pinocchio::SE3 at = peer.data.oMf[peer.flange];
  std::printf("pinocchio panda end pose at [0.1, -0.4, 0.3, -1.8, 0.2, 1.5, 0.7]: p = (%.12f, %.12f, %.12f)\n",
              at.translation()[0], at.translation()[1], at.translation()[2]);
  // The benches' target: 0.1 mm along x, 0.1 mrad about y (base frame).
  peer.p_target = at.translation() + Eigen::Vector3d(1e-4, 0, 0);
  peer.r_target = pinocchio::exp3(Eigen::Vector3d(0, 1e-4, 0)) * at.rotation();

  const int loops = 7, steps = 100000;
  std::vector<double> ns;
  double sink = 0;
  for (int l = 0; l < loops; ++l) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int s = 0; s < steps; ++s) {
      sink += peer.step(q)[0];
    }
    const auto t1 = std::chrono::steady_clock::now();
    ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / steps);
  }
  std::sort(ns.begin(), ns.end());
  const Vector7 next = peer.step(q);
  std::printf("pinocchio rg step (fixed basis): min %.1f ns, median %.1f ns a step (%d loops of %d; dq3 %.3e; %g)\n",
              ns.front(), ns[ns.size() / 2], loops, steps, next[Peer::FREE] - q[Peer::FREE], sink * 0);
  return 0;
}
