// From the validated config to the fixed-size model types (configuration time only).
#pragma once

#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/dynamics/plant.hpp"

namespace teleop::scenario {

template <int N>
dynamics::ArmParams<N> arm_params(const config::ArmConfig& a) {
  dynamics::ArmParams<N> p;
  for (int k = 0; k < N; ++k) {
    p.mass_kg[k] = a.mass_kg[static_cast<size_t>(k)];
    p.length_m[k] = a.length_m[static_cast<size_t>(k)];
  }
  p.gravity_mps2 = a.gravity_mps2;
  return p;
}

template <int N>
dynamics::Disturbance<N> disturbance(const config::SideConfig& side) {
  dynamics::Disturbance<N> d;
  for (size_t k = 0; k < side.disturbance_nm.size() && k < static_cast<size_t>(N); ++k) {
    const config::Sinusoid& s = side.disturbance_nm[k];
    d.amplitude_nm[k] = s.amplitude;
    d.omega_rad_s[k] = s.omega_rad_s;
    d.phase_rad[k] = s.phase_rad;
    d.offset_nm[k] = s.offset;
  }
  return d;
}

template <int N>
Vec<N> to_vec(const std::vector<double>& v) {
  Vec<N> out;
  for (int k = 0; k < N; ++k) out(k) = v[static_cast<size_t>(k)];
  return out;
}

inline dynamics::Integrator integrator(config::IntegratorKind k) {
  return k == config::IntegratorKind::kSemiImplicitEuler ? dynamics::Integrator::kSemiImplicitEuler
                                                         : dynamics::Integrator::kRk4;
}

}  // namespace teleop::scenario
