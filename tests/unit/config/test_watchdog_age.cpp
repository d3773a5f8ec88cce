// The automatic watchdog age (docs/safety.md#the-watchdogs-age): the incoming link's delay bound
// (its largest possible delay, or the 99.9 % quantile of a model without one, within its clamp)
// plus 0.5 s, and the words side.json gives for it.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "teleop/config/scenario.hpp"
#include "teleop/netem/link.hpp"

namespace teleop::config {
namespace {

using netem::DelayModelConfig;
using netem::LinkConfig;
using netem::watchdog_delay_bound;
using K = DelayModelConfig::Kind;

LinkConfig link_of(const DelayModelConfig& d) {
  LinkConfig l;
  l.delay = d;
  return l;
}

TEST(WatchdogDelayBound, BoundedModelsGiveTheirLargestDelay) {
  DelayModelConfig c;
  c.kind = K::kConstant;
  c.constant_s = 0.3;
  EXPECT_DOUBLE_EQ(watchdog_delay_bound(link_of(c)).s, 0.3);
  EXPECT_EQ(watchdog_delay_bound(link_of(c)).how, "constant 0.3 s");

  DelayModelConfig u;
  u.kind = K::kUniform;
  u.uniform_lo_s = 0.05;
  u.uniform_hi_s = 0.2;
  EXPECT_DOUBLE_EQ(watchdog_delay_bound(link_of(u)).s, 0.2);
  EXPECT_EQ(watchdog_delay_bound(link_of(u)).how, "uniform upper end 0.2 s");

  DelayModelConfig j = DelayModelConfig::paper_forward();
  j.noise_variance_s2 = 0.0;
  EXPECT_DOUBLE_EQ(watchdog_delay_bound(link_of(j)).s, 0.4 + 0.3 + 0.3);

  LinkConfig t;
  t.trace = {{0.0, 0.1, false, 1}, {1.0, 0.0, true, 2}, {2.0, 0.35, false, 3}};
  EXPECT_DOUBLE_EQ(watchdog_delay_bound(t).s, 0.35);
  EXPECT_EQ(watchdog_delay_bound(t).how, "the trace's largest delay 0.35 s");
}

// Unbounded models: the bound is exceeded by one delay with probability 1e-3, checked against
// each distribution's own tail function.
TEST(WatchdogDelayBound, UnboundedModelsGiveThe999Quantile) {
  DelayModelConfig n;
  n.kind = K::kNormal;
  n.normal_mean_s = 0.3;
  n.normal_stddev_s = 0.05;
  const double bn = watchdog_delay_bound(link_of(n)).s;
  EXPECT_NEAR(0.5 * std::erfc((bn - 0.3) / 0.05 / std::sqrt(2.0)), 1e-3, 1e-9);

  DelayModelConfig p;
  p.kind = K::kPareto;
  p.pareto_scale_s = 0.05;
  p.pareto_shape = 2.5;
  p.offset_s = 0.2;
  const double bp = watchdog_delay_bound(link_of(p)).s;
  EXPECT_NEAR(std::pow(0.05 / (bp - 0.2), 2.5), 1e-3, 1e-12);  // P(X > x) = (x_m / x)^alpha

  // The paper's forward jitter at its peak: 0.4 + 0.3 + w, w ~ N(0.3, 0.02).
  const netem::WatchdogDelayBound bj =
      watchdog_delay_bound(link_of(DelayModelConfig::paper_forward()));
  EXPECT_NEAR(0.5 * std::erfc((bj.s - 1.0) / std::sqrt(0.02) / std::sqrt(2.0)), 1e-3, 1e-9);
  EXPECT_NEAR(bj.s, 1.437, 5e-4);
  EXPECT_NE(bj.how.find("99.9 % quantile"), std::string::npos) << bj.how;
}

TEST(WatchdogDelayBound, TheClampAndTheRegimesApply) {
  DelayModelConfig p;
  p.kind = K::kPareto;
  p.pareto_scale_s = 0.2;
  p.pareto_shape = 2.5;
  p.max_s = 2.0;  // the quantile, 3.17 s, is past the clamp
  const netem::WatchdogDelayBound b = watchdog_delay_bound(link_of(p));
  EXPECT_DOUBLE_EQ(b.s, 2.0);
  EXPECT_NE(b.how.find("clamped to max_s 2 s"), std::string::npos) << b.how;

  LinkConfig m;
  DelayModelConfig c;
  c.kind = K::kConstant;
  c.constant_s = 0.1;
  m.regimes = {{c, 1.0}, {DelayModelConfig::paper_forward(), 1.0}};
  const netem::WatchdogDelayBound r = watchdog_delay_bound(m);
  EXPECT_NEAR(r.s, 1.437, 5e-4);
  EXPECT_EQ(r.how.rfind("regime 1's ", 0), 0u) << r.how;
}

const char* kUniformOutage = R"(
dof: 2
master {
  plant   { mass_kg: [1.2, 1.1] length_m: [1.0, 2.0] }
  nominal { mass_kg: [1.0, 1.0] length_m: [1.0, 2.0] }
  q0_rad: [0.5, 0.5]
}
slave {
  plant   { mass_kg: [1.3, 1.2] length_m: [1.0, 2.0] }
  nominal { mass_kg: [1.0, 1.0] length_m: [1.0, 2.0] }
  q0_rad: [0, 0]
}
network {
  channel: PACKET
  forward  { uniform { lo_s: 0.05 hi_s: 0.2 } loss { bernoulli: 0.05 }
             outage { start_s: 12 duration_s: 3 } }
  backward { normal { mean_s: 0.1 stddev_s: 0.01 } }
}
)";

// The issue's link: a uniform 50-200 ms delay, 5 % loss, a 3 s outage. Its watchdog is 0.7 s, not
// the 2 s clamp plus 0.5 s (2.5 s).
TEST(WatchdogAge, TheAutomaticAgeIsTheIncomingLinksBoundPlusTheMargin) {
  const Scenario sc = parse_scenario(kUniformOutage, "uniform.pbtxt");
  EXPECT_DOUBLE_EQ(safety_for(sc, Side::kSlave).watchdog_age_s, 0.2 + kWatchdogMarginS);
  EXPECT_EQ(watchdog_age_source(sc, Side::kSlave),
            "automatic: the forward link's uniform upper end 0.2 s + 0.5 s margin");
  const double master = safety_for(sc, Side::kMaster).watchdog_age_s;
  EXPECT_NEAR(master, 0.1 + 3.0902323 * 0.01 + 0.5, 1e-6);
  EXPECT_EQ(watchdog_age_source(sc, Side::kMaster).rfind("automatic: the backward link's 99.9 %", 0),
            0u)
      << watchdog_age_source(sc, Side::kMaster);
}

TEST(WatchdogAge, AGivenAgeIsKeptAndSaidSo) {
  const Scenario sc = parse_scenario(std::string(kUniformOutage) + "safety { watchdog_age_s: 1.5 }",
                                     "given.pbtxt");
  for (Side s : {Side::kMaster, Side::kSlave}) {
    EXPECT_DOUBLE_EQ(safety_for(sc, s).watchdog_age_s, 1.5);
    EXPECT_EQ(watchdog_age_source(sc, s), "given in the scenario (safety.watchdog_age_s)");
  }
}

TEST(WatchdogAge, TheShippedCase1GetsTheJittersQuantile) {
  const Scenario sc =
      load_scenario(TELEOP_SOURCE_DIR "/deploy/scenarios/case1_free_motion.pbtxt");
  // Forward: 0.4 + 0.3 + 0.3 + 3.09 sqrt(0.02); backward: 0.3 + 0.2 + 0.3 + 3.09 sqrt(0.02).
  EXPECT_NEAR(safety_for(sc, Side::kSlave).watchdog_age_s, 1.0 + 0.437 + 0.5, 5e-4);
  EXPECT_NEAR(safety_for(sc, Side::kMaster).watchdog_age_s, 0.8 + 0.437 + 0.5, 5e-4);
}

}  // namespace
}  // namespace teleop::config
