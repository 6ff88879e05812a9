// KDL's closest peer of `panda_pose/rg`, timed by hand (not in CI: it needs Debian's
// liborocos-kdl-dev). Build and run beside `cargo bench --bench steps` (benches/README.md,
// "The step against its peers"):
//
//   g++ -O3 -march=native benches/kdl/pinv_nso.cpp -o target/kdl_pinv_nso \
//       $(pkg-config --cflags --libs orocos-kdl)
//   taskset -c 1 target/kdl_pinv_nso
//
// The Panda as the same modified-DH chain as `rg_core::chain::panda()` (one fixed segment for the
// first origin, then seven RotZ joints whose tips are the next origins, the flange last), its end
// pose printed at the benches' posture in the `steps` bench's format so that the two models can
// be compared digit by digit; then `ChainIkSolverVel_pinv_nso::CartToJnt` (7-DOF velocity IK by
// the SVD pseudo-inverse, with the null-space gradient of the joint-range mid-points weighted
// 1/range², KDL's own H1) on a twist of the bench's size: the median and min of 5 loops of 10⁵
// calls. KDL's solver does no correction step; ours does.
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolvervel_pinv_nso.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "../panda_dh.hpp"

using namespace KDL;

int main() {
  using namespace panda_dh;

  // Modified DH: each origin is RotX(alpha) TransX(a) TransZ(d), then the joint's RotZ(q).
  auto origin = [&](int i) {
    return Frame(Rotation::RotX(alpha[i]), Vector(a[i], 0, 0)) * Frame(Vector(0, 0, d[i]));
  };
  Chain chain;
  chain.addSegment(Segment(Joint(Joint::Fixed), origin(0)));
  for (int i = 0; i < 7; i++)
    chain.addSegment(Segment(Joint(Joint::RotZ), i < 6 ? origin(i + 1) : Frame(Vector(0, 0, flange_d))));

  JntArray mid(7), weights(7), q(7), qdot(7);
  for (int i = 0; i < 7; i++) {
    mid(i) = 0.5 * (lower[i] + upper[i]);
    const double range = upper[i] - lower[i];
    weights(i) = 1.0 / (range * range);
    q(i) = posture[i];
  }

  Frame end;
  ChainFkSolverPos_recursive(chain).JntToCart(q, end);
  printf("panda end pose (KDL): p = (%.12f, %.12f, %.12f), R00 R10 R22 = %.9f %.9f %.9f\n", end.p.x(),
         end.p.y(), end.p.z(), end.M(0, 0), end.M(1, 0), end.M(2, 2));

  ChainIkSolverVel_pinv_nso solver(chain, mid, weights);
  const Twist twist(Vector(1e-4, 0, 0), Vector(0, 1e-4, 0));
  std::vector<double> ns;
  double sink = 0;
  for (int loop = 0; loop < 5; loop++) {
    const int calls = 100000;
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < calls; k++) {
      solver.CartToJnt(q, twist, qdot);
      sink += qdot(0);
    }
    const auto stop = std::chrono::steady_clock::now();
    ns.push_back(std::chrono::duration<double, std::nano>(stop - start).count() / calls);
  }
  std::sort(ns.begin(), ns.end());
  printf("kdl ChainIkSolverVel_pinv_nso::CartToJnt: median %.0f ns, min %.0f ns (sink %g)\n", ns[2], ns[0], sink);
  return 0;
}
