// Planar arm: the 2-DOF closed forms of docs/controller.md#the-plant, properties P1/P2 on sampled states, and every
// derived quantity against finite differences of the quantity it comes from.
#include <gtest/gtest.h>

#include <random>

#include "teleop/dynamics/planar_arm.hpp"

namespace teleop::dynamics {
namespace {

template <int N>
Vec<N> random_vec(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Vec<N> v;
  for (int k = 0; k < N; ++k) v(k) = u(rng);
  return v;
}

ArmParams<2> spec_nominal() { return {{1.0, 1.0}, {1.0, 2.0}, 9.81}; }
ArmParams<3> three_link() { return {{1.2, 0.9, 0.5}, {0.6, 0.5, 0.3}, 9.81}; }

TEST(PlanarArm2, MatchesTheSpecClosedForms) {
  const ArmParams<2> p{{1.3, 1.2}, {1.0, 2.0}, 9.81};
  const PlanarArm<2> arm(p);
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec<2> q = random_vec<2>(rng, -3, 3), dq = random_vec<2>(rng, -2, 2);
    const double m1 = 1.3, m2 = 1.2, l1 = 1.0, l2 = 2.0, g0 = 9.81, a = m2 * l1 * l2;
    const double c1 = std::cos(q(0)), c2 = std::cos(q(1)), s2 = std::sin(q(1));
    const double c12 = std::cos(q(0) + q(1));
    Mat<2> M;
    M << (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2 * a * c2, m2 * l2 * l2 + a * c2,
        m2 * l2 * l2 + a * c2, m2 * l2 * l2;
    Mat<2> C;
    C << -a * s2 * dq(1), -a * s2 * (dq(0) + dq(1)), a * s2 * dq(0), 0;
    Vec<2> g((m1 + m2) * g0 * l1 * c1 + m2 * g0 * l2 * c12, m2 * g0 * l2 * c12);
    EXPECT_TRUE(arm.inertia(q).isApprox(M, 1e-12));
    EXPECT_TRUE((arm.coriolis(q, dq) - C).norm() < 1e-12) << arm.coriolis(q, dq) << "\n" << C;
    EXPECT_TRUE(arm.gravity(q).isApprox(g, 1e-12));
    // terms() takes the closed form for N = 2; it must agree with the general sums.
    PlanarArm<2>::Terms fast, general;
    arm.terms(q, dq, fast);
    arm.terms_general(q, dq, general);
    EXPECT_LT((fast.M - M).norm(), 1e-12);
    EXPECT_LT((fast.C - C).norm(), 1e-12);
    EXPECT_LT((fast.g - g).norm(), 1e-12);
    EXPECT_LT((general.M - M).norm() + (general.C - C).norm() + (general.g - g).norm(), 1e-11);
  }
}

TEST(PlanarArm2, NominalLargestEigenvalueIs7PlusSqrt45) {
  const PlanarArm<2> arm(spec_nominal());
  EXPECT_NEAR(max_inertia_eigenvalue(arm), 7.0 + std::sqrt(45.0), 1e-9);
  EXPECT_NEAR(max_inertia_eigenvalue(arm), 13.708204, 1e-6);
  Mat<2> M0 = arm.inertia(Vec<2>(0.3, 0.0));
  Mat<2> want;
  want << 10, 6, 6, 4;  // 6 + 4 c2, 4 + 2 c2, 4 at q2 = 0
  EXPECT_TRUE(M0.isApprox(want, 1e-12));
}

template <int N>
void check_properties(const ArmParams<N>& p, std::uint64_t seed) {
  const PlanarArm<N> arm(p);
  std::mt19937_64 rng(seed);
  for (int trial = 0; trial < 200; ++trial) {
    const Vec<N> q = random_vec<N>(rng, -3.2, 3.2), dq = random_vec<N>(rng, -3, 3);
    const Mat<N> M = arm.inertia(q);
    // P1: symmetric positive definite.
    EXPECT_TRUE(M.isApprox(M.transpose(), 0.0));
    Eigen::SelfAdjointEigenSolver<Mat<N>> eig(M);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 1e-6);
    // P2: x^T (Mdot - 2C) x = 0 for all x, i.e. Mdot - 2C skew.
    const Mat<N> K = arm.inertia_rate(q, dq) - 2.0 * arm.coriolis(q, dq);
    EXPECT_LT((K + K.transpose()).norm(), 1e-10);
    // Mdot against a finite difference of M along dq.
    const double e = 1e-6;
    const Mat<N> fd = (arm.inertia(q + e * dq) - arm.inertia(q - e * dq)) / (2 * e);
    EXPECT_LT((fd - arm.inertia_rate(q, dq)).norm(), 1e-6);
    // C dq = Mdot dq - 1/2 d/dq (dq^T M dq): the Lagrangian identity, by finite differences.
    Vec<N> grad;
    for (int c = 0; c < N; ++c) {
      Vec<N> dqc = Vec<N>::Zero();
      dqc(c) = e;
      grad(c) = (dq.dot(arm.inertia(q + dqc) * dq) - dq.dot(arm.inertia(q - dqc) * dq)) / (2 * e);
    }
    const Vec<N> cdq = arm.inertia_rate(q, dq) * dq - 0.5 * grad;
    EXPECT_LT((arm.coriolis(q, dq) * dq - cdq).norm(), 1e-6);
    // g = dU/dq with U = g0 sum_k m_k y_k.
    auto potential = [&](const Vec<N>& x) {
      double u = 0.0, th = 0.0, y = 0.0;
      for (int k = 0; k < N; ++k) {
        th += x(k);
        y += p.length_m[k] * std::sin(th);
        u += p.mass_kg[k] * p.gravity_mps2 * y;
      }
      return u;
    };
    for (int c = 0; c < N; ++c) {
      Vec<N> dqc = Vec<N>::Zero();
      dqc(c) = e;
      EXPECT_NEAR(arm.gravity(q)(c), (potential(q + dqc) - potential(q - dqc)) / (2 * e), 1e-6);
    }
    // J = dx/dq and Jdot dq = d/dt (J dq) along dq.
    const Eigen::Matrix<double, 2, N> J = arm.jacobian(q);
    for (int c = 0; c < N; ++c) {
      Vec<N> dqc = Vec<N>::Zero();
      dqc(c) = e;
      const Vec<2> col = (arm.position(q + dqc) - arm.position(q - dqc)) / (2 * e);
      EXPECT_LT((col - J.col(c)).norm(), 1e-6);
    }
    const Vec<2> jd = (arm.jacobian(q + e * dq) * dq - arm.jacobian(q - e * dq) * dq) / (2 * e);
    EXPECT_LT((jd - arm.jacobian_rate_times_velocity(q, dq)).norm(), 1e-6);
  }
}

TEST(PlanarArm2, PropertiesOnSampledStates) {
  check_properties<2>({{1.3, 1.2}, {1.0, 2.0}, 9.81}, 11);
}
TEST(PlanarArm3, PropertiesOnSampledStates) { check_properties<3>(three_link(), 12); }

TEST(PlanarArm3, KineticEnergyMatchesPointMasses) {
  // T = 1/2 sum_k m_k |v_k|^2 computed from the point positions by finite differences.
  const ArmParams<3> p = three_link();
  const PlanarArm<3> arm(p);
  const Vec<3> q(0.4, -0.7, 1.1), dq(0.3, -0.5, 0.8);
  auto points = [&](const Vec<3>& x) {
    std::array<Vec<2>, 3> pts;
    double th = 0.0;
    Vec<2> pos = Vec<2>::Zero();
    for (int k = 0; k < 3; ++k) {
      th += x(k);
      pos += p.length_m[k] * Vec<2>(std::cos(th), std::sin(th));
      pts[k] = pos;
    }
    return pts;
  };
  const double e = 1e-6;
  const auto a = points(q + e * dq), b = points(q - e * dq);
  double T = 0.0;
  for (int k = 0; k < 3; ++k) T += 0.5 * p.mass_kg[k] * ((a[k] - b[k]) / (2 * e)).squaredNorm();
  EXPECT_NEAR(0.5 * dq.dot(arm.inertia(q) * dq), T, 1e-8);
}

TEST(ArmParams, ValidateNamesEveryBadField) {
  ArmParams<2> p{{1.0, -1.0}, {0.0, 2.0}, -1.0};
  Problems pr;
  p.validate(pr);
  ASSERT_EQ(pr.list().size(), 3u);
  EXPECT_EQ(pr.list()[0].path, "length_m[0]");
  EXPECT_EQ(pr.list()[1].path, "mass_kg[1]");
  EXPECT_EQ(pr.list()[2].path, "gravity_mps2");
}

}  // namespace
}  // namespace teleop::dynamics
