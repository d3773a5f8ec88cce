// Fixed-size Eigen types used on the real-time path, and the supported degrees of freedom.
#pragma once

#include <Eigen/Core>

namespace teleop {

/// Column vector of N doubles (joint space when N is the DOF).
template <int N>
using Vec = Eigen::Matrix<double, N, 1>;

/// N x N matrix (inertia, Coriolis, Jacobians of a planar arm).
template <int N>
using Mat = Eigen::Matrix<double, N, N>;

/// The degrees of freedom the executables are built for (the paper: 2 in simulation, 3 in the
/// experiment). The templates work for any N >= 1.
inline constexpr int kMinDof = 2;
inline constexpr int kMaxDof = 3;

}  // namespace teleop
