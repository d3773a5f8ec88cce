// Plant integration: energy conservation of the free arm, integrator order, the contact model.
#include <gtest/gtest.h>

#include "teleop/dynamics/plant.hpp"

namespace teleop::dynamics {
namespace {

template <int N>
double energy(const Plant<N>& p) {
  const PlanarArm<N>& arm = p.arm();
  double u = 0.0, th = 0.0, y = 0.0;
  for (int k = 0; k < N; ++k) {
    th += p.q()(k);
    y += arm.params().length_m[k] * std::sin(th);
    u += arm.params().mass_kg[k] * arm.params().gravity_mps2 * y;
  }
  return 0.5 * p.dq().dot(arm.inertia(p.q()) * p.dq()) + u;
}

TEST(Plant, Rk4ConservesEnergyOfTheFreeArm) {
  Plant<3> plant({{1.2, 0.9, 0.5}, {0.6, 0.5, 0.3}, 9.81}, {}, Integrator::kRk4);
  plant.set_state(Vec<3>(0.3, 0.5, -0.4), Vec<3>(0.0, 1.0, 0.0));
  const double e0 = energy(plant);
  for (int k = 0; k < 5000; ++k) plant.step(k * 1e-3, 1e-3, Vec<3>::Zero(), Contact{});
  EXPECT_NEAR(energy(plant), e0, 1e-7 * std::abs(e0) + 1e-9);
}

TEST(Plant, Rk4IsFourthOrder) {
  // Halving h divides the error against a fine reference by about 16.
  auto run = [](double h) {
    Plant<2> p({{1.2, 1.1}, {1.0, 2.0}, 9.81}, {}, Integrator::kRk4);
    p.set_state(Vec<2>(0.5, 0.5), Vec<2>::Zero());
    const int n = static_cast<int>(std::lround(1.0 / h));
    for (int k = 0; k < n; ++k) p.step(k * h, h, Vec<2>(1.0, -0.5), Contact{});
    return p.q();
  };
  const Vec<2> ref = run(1e-4);
  const double e1 = (run(0.02) - ref).norm(), e2 = (run(0.01) - ref).norm();
  EXPECT_GT(e1 / e2, 12.0);
  EXPECT_LT(e1 / e2, 20.0);
}

TEST(Plant, SemiImplicitEulerIsFirstOrderAndClose) {
  auto run = [](Integrator integ, double h) {
    Plant<2> p({{1.2, 1.1}, {1.0, 2.0}, 9.81}, {}, integ);
    p.set_state(Vec<2>(0.5, 0.5), Vec<2>::Zero());
    const int n = static_cast<int>(std::lround(1.0 / h));
    for (int k = 0; k < n; ++k) p.step(k * h, h, Vec<2>::Zero(), Contact{});
    return p.q();
  };
  const Vec<2> ref = run(Integrator::kRk4, 1e-4);
  const double e1 = (run(Integrator::kSemiImplicitEuler, 2e-3) - ref).norm();
  const double e2 = (run(Integrator::kSemiImplicitEuler, 1e-3) - ref).norm();
  EXPECT_GT(e1 / e2, 1.6);
  EXPECT_LT(e1 / e2, 2.5);
  EXPECT_LT(e2, 0.05);
}

TEST(Plant, AccelerationSolvesEquationOne) {
  // M ddq + C dq + g = tau + d(t), checked on the returned acceleration.
  Disturbance<2> d;
  d.amplitude_nm = {0.2, 0.2};
  d.omega_rad_s = {1.0, 1.0};
  d.phase_rad = {0.0, 1.5707963267948966};
  Plant<2> plant({{1.3, 1.2}, {1.0, 2.0}, 9.81}, d, Integrator::kRk4);
  const Vec<2> q(0.2, -0.3), dq(0.5, 0.1), tau(3.0, -1.0);
  Vec<2> ddq, fc;
  plant.accelerations(0.7, q, dq, tau, Contact{}, ddq, fc);
  const PlanarArm<2>& a = plant.arm();
  const Vec<2> lhs = a.inertia(q) * ddq + a.coriolis(q, dq) * dq + a.gravity(q);
  const Vec<2> rhs = tau + Vec<2>(0.2 * std::sin(0.7), 0.2 * std::cos(0.7));
  EXPECT_LT((lhs - rhs).norm(), 1e-12);
  EXPECT_EQ(fc.norm(), 0.0);
}

TEST(Plant, ContactForceObeysEquation57) {
  // With the augmented dynamics, the logged joint torque equals J^T F_cart with F_cart from eq.
  // (57) at the resulting acceleration, and the dynamics hold with it as an external torque.
  Plant<2> plant({{1.3, 1.2}, {1.0, 2.0}, 9.81}, {}, Integrator::kRk4);
  const Vec<2> q(0.2, -0.3), dq(0.5, 0.1), tau(3.0, -1.0);
  Contact c;
  c.active = true;
  c.mass_kg = 0.5;
  c.damping_ns_m = 5;
  c.stiffness_n_m = 50;
  const PlanarArm<2>& a = plant.arm();
  c.x_e = a.position(q) + Vec<2>(0.05, -0.02);
  Vec<2> ddq, fc;
  plant.accelerations(0.0, q, dq, tau, c, ddq, fc);
  const Eigen::Matrix<double, 2, 2> J = a.jacobian(q);
  const Vec<2> ddx = J * ddq + a.jacobian_rate_times_velocity(q, dq);
  const Vec<2> f_cart =
      c.mass_kg * (-ddx) + c.damping_ns_m * (-(J * dq)) + c.stiffness_n_m * (c.x_e - a.position(q));
  EXPECT_LT((fc - J.transpose() * f_cart).norm(), 1e-12);
  const Vec<2> lhs = a.inertia(q) * ddq + a.coriolis(q, dq) * dq + a.gravity(q);
  EXPECT_LT((lhs - (tau + fc)).norm(), 1e-10);
}

TEST(Plant, StepReportsTheStartOfStepAcceleration) {
  Plant<2> plant({{1.3, 1.2}, {1.0, 2.0}, 9.81}, {}, Integrator::kRk4);
  plant.set_state(Vec<2>(0.2, -0.3), Vec<2>(0.5, 0.1));
  Vec<2> ddq, fc;
  plant.accelerations(0.0, plant.q(), plant.dq(), Vec<2>(1, 2), Contact{}, ddq, fc);
  plant.step(0.0, 1e-3, Vec<2>(1, 2), Contact{});
  EXPECT_LT((plant.ddq() - ddq).norm(), 1e-15);
}

}  // namespace
}  // namespace teleop::dynamics
