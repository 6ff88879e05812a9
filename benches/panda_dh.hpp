// The Franka Panda as `rg_core::chain::panda()` builds it, for the C++ peers of the steps bench
// (benches/kdl/pinv_nso.cpp, benches/pinocchio/rg_step.cpp): one copy, so the peers' models
// cannot drift from each other. Modified DH: each origin is RotX(alpha) TransX(a) TransZ(d),
// then the joint's RotZ(q); the flange is `flange_d` along z after joint 7. Limits in rad
// (Franka's datasheet); `posture` is the benches' `ARM_Q`.
#pragma once

#include <cmath>

namespace panda_dh {
constexpr double h = M_PI / 2;
constexpr double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
constexpr double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
constexpr double alpha[7] = {0, -h, h, h, -h, h, h};
constexpr double flange_d = 0.107;
constexpr double lower[7] = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
constexpr double upper[7] = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
constexpr double posture[7] = {0.1, -0.4, 0.3, -1.8, 0.2, 1.5, 0.7};
}  // namespace panda_dh
