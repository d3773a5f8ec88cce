// Shared sample arms and controller inputs for the control-path tests and benchmarks.
#pragma once

#include "teleop/control/controller_io.hpp"
#include "teleop/dynamics/planar_arm.hpp"

namespace teleop::testing {

/// An N-link arm: masses 1 + 0.1 k kg, lengths 1 + 0.5 k m, g0 = 9.81.
template <int N>
dynamics::ArmParams<N> sample_arm() {
  dynamics::ArmParams<N> p;
  for (int k = 0; k < N; ++k) {
    p.mass_kg[k] = 1.0 + 0.1 * k;
    p.length_m[k] = 1.0 + 0.5 * k;
  }
  return p;
}

/// A controller input away from every special case (|e| > delta, non-zero velocities).
template <int N>
control::ControllerInput<N> sample_input() {
  control::ControllerInput<N> in;
  for (int k = 0; k < N; ++k) {
    in.q(k) = 0.3 - 0.1 * k;
    in.dq(k) = 0.2;
    in.ddq(k) = -0.4;
    in.q_remote(k) = 0.1 * k;
    in.dq_remote(k) = -0.1;
    in.ddq_remote(k) = 0.3;
  }
  return in;
}

}  // namespace teleop::testing
