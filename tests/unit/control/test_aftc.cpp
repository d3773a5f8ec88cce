// AFTC step against the golden vectors (tests/data/golden-control-step.json, from an independent
// implementation) and against independent formulas (Chebyshev, finite differences).
#include <gtest/gtest.h>

#include <cmath>

#include "teleop/control/aftc.hpp"
#include "teleop/control/chebyshev.hpp"
#include "teleop/core/json.hpp"

namespace teleop::control {
namespace {

using json::Json;

const Json& golden() {
  static const Json j =
      json::read_json_file(TELEOP_SOURCE_DIR "/tests/data/golden-control-step.json");
  return j;
}

AftcParams golden_params() {
  const Json& p = golden()["params"];
  AftcParams a;
  a.a1 = p["a1"].num();
  a.a2 = p["a2"].num();
  a.b1 = p["b1"].num();
  a.b2 = p["b2"].num();
  a.p1 = p["p1"].num();
  a.p2 = p["p2"].num();
  a.k1 = p["k1"].num();
  a.delta = p["delta"].num();
  a.c1 = p["c1"].num();
  a.c2 = p["c2"].num();
  a.p3 = p["p3"].num();
  a.p4 = p["p4"].num();
  a.phi = p["phi"].num();
  a.gamma = p["gam"].num();
  a.mu = p["mu"].num();
  a.cheb_order = static_cast<int>(p["cheb_n"].num());
  a.input_scale = p["in_scale"].num();
  return a;
}

dynamics::ArmParams<2> golden_nominal() {
  const Json& n = golden()["nominal"];
  return {{n["m1"].num(), n["m2"].num()}, {n["l1"].num(), n["l2"].num()}, 9.81};
}

Vec<2> v2(const Json& j) { return Vec<2>(j[0].num(), j[1].num()); }

ControllerInput<2> golden_input(const Json& in) {
  ControllerInput<2> x;
  x.q = v2(in["q"]);
  x.dq = v2(in["dq"]);
  x.ddq = v2(in["ddq_prev"]);
  x.q_remote = v2(in["remote_q"]);
  x.dq_remote = v2(in["remote_dq"]);
  x.ddq_remote = v2(in["remote_ddq"]);
  return x;
}

void expect_vec(const Vec<2>& got, const Json& want, const char* what, int c) {
  for (int l = 0; l < 2; ++l) {
    EXPECT_NEAR(got(l), want[static_cast<size_t>(l)].num(), 1e-9)
        << what << "[" << l << "] case " << c;
  }
}

TEST(AftcGolden, EveryCaseMatchesTheIndependentImplementation) {
  const Json& cases = golden()["cases"];
  ASSERT_EQ(cases.array.size(), 4u);
  bool saw_inside_delta = false, saw_zero_w = false;
  for (size_t c = 0; c < cases.array.size(); ++c) {
    const Json& cs = cases[c];
    Aftc<2> aftc;
    aftc.configure(golden_params(), golden_nominal(), golden()["params"]["h"].num());
    Aftc<2>::Weights w(19, 2);
    const Json& wj = cs["inputs"]["W_hat"];
    for (int r = 0; r < 19; ++r)
      for (int l = 0; l < 2; ++l)
        w(r, l) = wj[static_cast<size_t>(r)][static_cast<size_t>(l)].num();
    saw_zero_w = saw_zero_w || w.isZero(0.0);
    aftc.set_weights(w);
    ControllerOutput<2> out;
    aftc.update(golden_input(cs["inputs"]), out);
    const Json& a = cs["aftc"];
    const int ci = static_cast<int>(c);
    expect_vec(out.e, a["e"], "e", ci);
    expect_vec(out.de, a["de"], "de", ci);
    expect_vec(out.s_wzw, a["S_wzw"], "S_wzw", ci);
    expect_vec(out.psi, a["Psi_diag"], "Psi", ci);
    expect_vec(out.S, a["S"], "S", ci);
    expect_vec(out.F, a["F"], "F", ci);
    saw_inside_delta = saw_inside_delta || std::abs(out.e(0)) < 0.01 || std::abs(out.e(1)) < 0.01;
    ASSERT_EQ(aftc.basis().size(), 19);
    for (int b = 0; b < 19; ++b)
      EXPECT_NEAR(aftc.basis()(b), a["basis"][static_cast<size_t>(b)].num(), 1e-9) << "basis " << b;
    for (int r = 0; r < 19; ++r)
      for (int l = 0; l < 2; ++l)
        EXPECT_NEAR(aftc.weights()(r, l),
                    a["W_next"][static_cast<size_t>(r)][static_cast<size_t>(l)].num(), 1e-9)
            << "W_next(" << r << "," << l << ") case " << c;
  }
  EXPECT_TRUE(saw_inside_delta) << "the golden set should exercise the |e| < delta branch";
  EXPECT_TRUE(saw_zero_w);
}

TEST(Chebyshev, MatchesCosineFormAndOrder) {
  // T_k(x) = cos(k acos x) on [-1, 1]; inputs are squashed by tanh(x / x_s) first.
  Eigen::Matrix<double, 3, 1> x(0.7, -1.9, 4.0);
  Eigen::Matrix<double, 3 * 5 + 1, 1> out;
  chebyshev_basis(x, 5, 2.0, out);
  EXPECT_EQ(out(0), 1.0);
  for (int i = 0; i < 3; ++i) {
    const double s = std::tanh(x(i) / 2.0);
    for (int k = 1; k <= 5; ++k) {
      EXPECT_NEAR(out(1 + i * 5 + (k - 1)), std::cos(k * std::acos(s)), 1e-12) << i << "," << k;
    }
  }
}

TEST(Chebyshev, HandComputedValues) {
  // x = tanh(1) = 0.7615941559557649: T1 = x, T2 = 2x^2 - 1, T3 = 4x^3 - 3x.
  Eigen::Matrix<double, 1, 1> x(2.0);
  Eigen::Matrix<double, 4, 1> out;
  chebyshev_basis(x, 3, 2.0, out);
  EXPECT_NEAR(out(1), 0.7615941559557649, 1e-15);
  EXPECT_NEAR(out(2), 0.16005131677194773, 1e-14);
  EXPECT_NEAR(out(3), -0.5178058609426843, 1e-14);
}

TEST(AftcAdaptiveLaw, ForwardEulerStepMatchesHandComputation) {
  // eq. (29): W+ = W + h gamma (theta S^T - mu W). Take W = 1 everywhere, then one step.
  Aftc<2> aftc;
  AftcParams p;
  aftc.configure(p, {{1, 1}, {1, 2}, 9.81}, 0.001);
  Aftc<2>::Weights w = Aftc<2>::Weights::Ones(19, 2);
  aftc.set_weights(w);
  ControllerInput<2> in;
  in.q << 0.3, -0.2;
  in.dq << 0.1, 0.0;
  in.ddq << 0.0, 0.5;
  in.q_remote << 0.1, -0.1;
  in.dq_remote << 0.0, 0.2;
  in.ddq_remote << 0.0, 0.0;
  ControllerOutput<2> out;
  aftc.update(in, out);
  const Aftc<2>::Basis theta = aftc.basis();
  for (int r = 0; r < 19; ++r) {
    for (int l = 0; l < 2; ++l) {
      const double want = 1.0 + 0.001 * 20.0 * (theta(r) * out.S(l) - 0.1 * 1.0);
      EXPECT_NEAR(aftc.weights()(r, l), want, 1e-14);
    }
  }
  // The torque used W before the step: F includes -W^T theta with W = 1, i.e. -sum(theta).
  Aftc<2> zero;
  zero.configure(p, {{1, 1}, {1, 2}, 9.81}, 0.001);
  ControllerOutput<2> out0;
  zero.update(in, out0);
  EXPECT_NEAR(out.F(0), out0.F(0) - theta.sum(), 1e-12);
  EXPECT_NEAR(out.F(1), out0.F(1) - theta.sum(), 1e-12);
}

TEST(AftcSurface, PsiIsTheDerivativeOfSwzwAwayFromDelta) {
  AftcParams p;
  Aftc<2> aftc;
  aftc.configure(p, {{1, 1}, {1, 2}, 9.81}, 0.001);
  for (double e : {-1.3, -0.4, -0.05, -0.006, 0.002, 0.007, 0.03, 0.5, 2.0}) {
    const double step = 1e-7;
    auto swzw = [&](double x) {
      ControllerInput<2> in;
      in.q << x, 0.5;
      in.dq.setZero();
      in.ddq.setZero();
      in.q_remote.setZero();
      in.dq_remote.setZero();
      in.ddq_remote.setZero();
      ControllerOutput<2> out;
      Aftc<2> a;
      a.configure(p, {{1, 1}, {1, 2}, 9.81}, 0.001);
      a.update(in, out);
      return std::make_pair(out.s_wzw(0), out.psi(0));
    };
    const double fd = (swzw(e + step).first - swzw(e - step).first) / (2 * step);
    EXPECT_NEAR(swzw(e).second, fd, 1e-5 * std::max(1.0, std::abs(fd))) << "e = " << e;
  }
}

TEST(AftcSurface, ContinuousAtDeltaWithTheSpecSlopes) {
  AftcParams p;
  Aftc<2> aftc;
  aftc.configure(p, {{1, 1}, {1, 2}, 9.81}, 0.001);
  EXPECT_NEAR(aftc.r1(), 5.108291, 1e-6);
  EXPECT_NEAR(aftc.r2(), 127.707277, 1e-6);
  auto eval = [&](double e) {
    ControllerInput<2> in;
    in.q << e, 0.0;
    in.dq.setZero();
    in.ddq.setZero();
    in.q_remote.setZero();
    in.dq_remote.setZero();
    in.ddq_remote.setZero();
    ControllerOutput<2> out;
    aftc.update(in, out);
    return out;
  };
  const double d = p.delta;
  EXPECT_NEAR(eval(d * (1 - 1e-12)).s_wzw(0), 0.0638536, 1e-7);
  EXPECT_NEAR(eval(d).s_wzw(0), 0.0638536, 1e-7);
  EXPECT_NEAR(eval(-d).s_wzw(0), -0.0638536, 1e-7);         // odd
  EXPECT_NEAR(eval(d).psi(0), 3.9071, 1e-4);                // delta+
  EXPECT_NEAR(eval(d * (1 - 1e-12)).psi(0), 7.6624, 1e-4);  // delta-
}

TEST(AftcConfigure, RejectsEveryBadGainAtOnce) {
  AftcParams p;
  p.p3 = 1.2;
  p.p4 = 0.9;
  p.k1 = 2.5;
  p.mu = -1;
  Aftc<2> aftc;
  try {
    aftc.configure(p, {{1, 1}, {1, 2}, 9.81}, 0.001);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("p3 = 1.2: must be in (0, 1)"), std::string::npos) << w;
    EXPECT_NE(w.find("p4 = 0.9: must be > 1"), std::string::npos) << w;
    EXPECT_NE(w.find("k1 = 2.5: must be in (0, 2)"), std::string::npos) << w;
    EXPECT_NE(w.find("mu = -1"), std::string::npos) << w;
    EXPECT_NE(w.find("k1*p1 = 1.25: must be < 1"), std::string::npos) << w;
  }
}

TEST(AftcGravityAndLimit, OptionalFeedforwardAndSaturation) {
  AftcParams p;
  dynamics::ArmParams<2> nom{{1, 1}, {1, 2}, 9.81};
  ControllerInput<2> in;
  in.q << 0.3, -0.2;
  in.dq << 0.1, 0.0;
  in.ddq << 0.0, 0.5;
  in.q_remote << 0.1, -0.1;
  in.dq_remote << 0.0, 0.2;
  in.ddq_remote << 0.0, 0.0;
  Aftc<2> plain, ff, lim;
  plain.configure(p, nom, 0.001);
  p.gravity_ff = true;
  ff.configure(p, nom, 0.001);
  p.gravity_ff = false;
  p.torque_limit = 1.0;
  lim.configure(p, nom, 0.001);
  ControllerOutput<2> a, b, c;
  plain.update(in, a);
  ff.update(in, b);
  lim.update(in, c);
  const Vec<2> g0 = dynamics::PlanarArm<2>(nom).gravity(in.q);
  EXPECT_NEAR(b.F(0) - a.F(0), g0(0), 1e-12);
  EXPECT_NEAR(b.F(1) - a.F(1), g0(1), 1e-12);
  ASSERT_GT(a.F.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LE(c.F.cwiseAbs().maxCoeff(), 1.0);
}

}  // namespace
}  // namespace teleop::control
