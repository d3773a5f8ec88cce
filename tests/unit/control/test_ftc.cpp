// FTC baseline against the golden vectors and a hand computation.
#include <gtest/gtest.h>

#include "teleop/control/ftc.hpp"
#include "teleop/core/json.hpp"

namespace teleop::control {
namespace {

using json::Json;

Vec<2> v2(const Json& j) { return Vec<2>(j[0].num(), j[1].num()); }

TEST(FtcGolden, EveryCaseMatchesTheIndependentImplementation) {
  const Json g = json::read_json_file(TELEOP_SOURCE_DIR "/tests/data/golden-control-step.json");
  const Json& p = g["params"];
  FtcParams f;
  f.beta = p["beta"].num();
  f.gamma = p["gamma_f"].num();
  f.K = p["K"].num();
  f.eta = p["eta"].num();
  f.phi = p["phi"].num();
  for (size_t c = 0; c < g["cases"].array.size(); ++c) {
    const Json& cs = g["cases"][c];
    Ftc<2> ftc;
    ftc.configure(f, {{1, 1}, {1, 2}, 9.81}, p["h"].num());
    ControllerInput<2> in;
    in.q = v2(cs["inputs"]["q"]);
    in.dq = v2(cs["inputs"]["dq"]);
    in.ddq = v2(cs["inputs"]["ddq_prev"]);
    in.q_remote = v2(cs["inputs"]["remote_q"]);
    in.dq_remote = v2(cs["inputs"]["remote_dq"]);
    in.ddq_remote = v2(cs["inputs"]["remote_ddq"]);
    ControllerOutput<2> out;
    ftc.update(in, out);
    for (int l = 0; l < 2; ++l) {
      const size_t L = static_cast<size_t>(l);
      EXPECT_NEAR(out.e(l), cs["ftc"]["e"][L].num(), 1e-9);
      EXPECT_NEAR(out.de(l), cs["ftc"]["de"][L].num(), 1e-9);
      EXPECT_NEAR(out.S(l), cs["ftc"]["S"][L].num(), 1e-9);
      EXPECT_NEAR(out.F(l), cs["ftc"]["F"][L].num(), 1e-9) << "case " << c << " joint " << l;
    }
  }
}

TEST(Ftc, HandComputedStepAtRest) {
  // q = 0, dq = 0, remote q = (-0.1, 0): e = (0.1, 0), de = 0, S = e, sig(de)^(2-g) = 0.
  // v = -K S - eta tanh(S/phi) = (-0.5 - 5 tanh(10), 0); F = M0(0) v + g0(0).
  // M0(0) = [[10, 6], [6, 4]] for m = (1,1), l = (1,2); g0(0) = (2*9.81*1 + 9.81*2, 9.81*2).
  Ftc<2> ftc;
  ftc.configure(FtcParams{}, {{1, 1}, {1, 2}, 9.81}, 0.001);
  ControllerInput<2> in;
  in.q.setZero();
  in.dq.setZero();
  in.ddq.setZero();
  in.q_remote << -0.1, 0.0;
  in.dq_remote.setZero();
  in.ddq_remote.setZero();
  ControllerOutput<2> out;
  ftc.update(in, out);
  const double v0 = -0.5 - 5.0 * std::tanh(10.0);
  EXPECT_NEAR(out.F(0), 10.0 * v0 + 39.24, 1e-12);
  EXPECT_NEAR(out.F(1), 6.0 * v0 + 19.62, 1e-12);
}

TEST(Ftc, DirectEdotIsABackwardDifference) {
  FtcParams f;
  f.edot = FtcEdot::kDirect;
  Ftc<2> ftc;
  ftc.configure(f, {{1, 1}, {1, 2}, 9.81}, 0.001);
  ControllerInput<2> in;
  in.q << 0.2, 0.1;
  in.dq.setConstant(5.0);
  in.ddq.setZero();
  in.q_remote.setZero();
  in.dq_remote.setZero();
  in.ddq_remote.setZero();
  ControllerOutput<2> out;
  ftc.update(in, out);
  EXPECT_EQ(out.de(0), 0.0);  // first step: no history
  in.q << 0.2005, 0.099;
  ftc.update(in, out);
  EXPECT_NEAR(out.de(0), 0.5, 1e-9);
  EXPECT_NEAR(out.de(1), -1.0, 1e-9);
}

TEST(FtcConfigure, GammaOutsideOneTwoIsRejected) {
  FtcParams f;
  f.gamma = 2.0;
  Ftc<2> ftc;
  EXPECT_THROW(ftc.configure(f, {{1, 1}, {1, 2}, 9.81}, 0.001), ConfigError);
}

}  // namespace
}  // namespace teleop::control
