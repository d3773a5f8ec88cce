// `teleop-sim --seed N` reseeds every random stream of both links: the delay noise of every model
// and of every Markov regime, loss (Bernoulli, Gilbert-Elliott), duplication and the regime
// switching. Tested where the flag acts: a scenario as loaded, sim::apply_seed() (what
// SimOptions::seed does), then the netem::Link the simulator builds from each direction.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/netem/link.hpp"
#include "teleop/sim/sim.hpp"

namespace teleop {
namespace {

constexpr double kStep = 0.001;  // the scenario's control step: one packet per step
constexpr int kFirst = 10;       // two seeds must differ among the first kFirst packets

// Case 1 with the network block replaced: `link` (the body of a Link message) both ways.
config::Scenario scenario(const std::string& link) {
  std::ifstream in(TELEOP_SOURCE_DIR "/deploy/scenarios/case1_free_motion.pbtxt");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::size_t a = text.find("\nnetwork {");
  const std::size_t b = text.find("\n}\n", a);
  text.replace(a + 1, b + 2 - (a + 1),
               "network {\n  forward { " + link + " seed: 1 }\n  backward { " + link +
                   " seed: 2 }\n  channel: PACKET\n}\n");
  return config::parse_scenario(text, "seed-test.pbtxt");
}

std::uint64_t bits(double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

// Everything random about the first n packets on one direction, as bits: the packet channel's
// decision (drop reason, delay, duplicate) and the paper channel's delay_s() at the same time.
std::vector<std::uint64_t> fates(const netem::LinkConfig& config, int n) {
  netem::Link link(config), paper(config);
  std::vector<std::uint64_t> out;
  for (int k = 0; k < n; ++k) {
    const double t = kStep * k;
    netem::Decision d;
    link.decide(static_cast<std::uint64_t>(k), t, d);
    out.push_back(static_cast<std::uint64_t>(d.drop));
    out.push_back(bits(d.delay_s));
    out.push_back(d.duplicate);
    out.push_back(bits(paper.delay_s(static_cast<std::uint64_t>(k), t)));
  }
  return out;
}

// The first `n` regime switch times (the schedule), sampled every step.
std::vector<std::uint64_t> switches(const netem::LinkConfig& config, int n) {
  netem::Link link(config);
  std::vector<std::uint64_t> out;
  int regime = 0;
  for (long k = 0; static_cast<int>(out.size()) < n && k < 10'000'000; ++k) {
    const int r = link.regime_at(kStep * static_cast<double>(k));
    if (r != regime) out.push_back(static_cast<std::uint64_t>(k) << 8 | static_cast<unsigned>(r));
    regime = r;
  }
  return out;
}

config::Scenario seeded(const config::Scenario& base, std::uint64_t seed) {
  config::Scenario sc = base;
  sim::apply_seed(sc, seed);
  return sc;
}

// How many of the first n entries (packets) agree.
std::size_t leading_equal(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b,
                          std::size_t per_packet) {
  std::size_t k = 0;
  while (k < a.size() && k < b.size() && a[k] == b[k]) ++k;
  return k / per_packet;
}

struct Case {
  const char* name;
  std::string link;
  bool random;  // false: nothing random (the constant delay), seeds must not matter
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class SeedFollowsTheLink : public ::testing::TestWithParam<Case> {};

TEST_P(SeedFollowsTheLink, DifferentSeedsDifferEarlyAndTheSameSeedRepeatsBitwise) {
  const Case& c = GetParam();
  const config::Scenario base = scenario(c.link);
  const config::Scenario s1 = seeded(base, 1), s1b = seeded(base, 1), s2 = seeded(base, 2);
  for (const bool forward : {true, false}) {
    auto link = [&](const config::Scenario& sc) -> const netem::LinkConfig& {
      return forward ? sc.network.forward.link : sc.network.backward.link;
    };
    const char* dir = forward ? "forward" : "backward";
    // The same seed: the same bits, over a longer stretch (several regime switches).
    EXPECT_EQ(fates(link(s1), 5000), fates(link(s1b), 5000)) << c.name << " " << dir;
    const std::vector<std::uint64_t> a = fates(link(s1), kFirst), b = fates(link(s2), kFirst);
    if (c.random) {
      EXPECT_NE(a, b) << c.name << " " << dir << ": seeds 1 and 2 agree on the first " << kFirst
                      << " packets";
    } else {
      EXPECT_EQ(a, b) << c.name << " " << dir;
    }
    // Printed: how far two seeds agree (0 is what a reseeded stream gives).
    std::printf("%-28s %-8s seeds 1 and 2: first %zu of %d packets identical\n", c.name, dir,
                leading_equal(a, b, 4), kFirst);
  }
}

const std::string kConst = "constant { delay_s: 0.1 }";

INSTANTIATE_TEST_SUITE_P(
    EveryModel, SeedFollowsTheLink,
    ::testing::Values(
        Case{"constant", kConst, false}, Case{"uniform", "uniform { lo_s: 0.05 hi_s: 0.2 }", true},
        Case{"normal", "normal { mean_s: 0.1 stddev_s: 0.02 }", true},
        Case{"pareto", "pareto { scale_s: 0.01 shape: 2 offset_s: 0.05 }", true},
        Case{"paper_jitter", "paper_jitter { }", true},
        Case{"paper_jitter_hold0", "paper_jitter { hold_s: 0 }", true},
        // Two noisy regimes; the dwell is long, so the first packets are all in regime 0.
        Case{"markov_normal_uniform",
             "regimes { delay { normal { mean_s: 0.1 stddev_s: 0.02 } } mean_dwell_s: 2 } "
             "regimes { delay { uniform { lo_s: 0.2 hi_s: 0.4 } } mean_dwell_s: 2 }",
             true},
        // Regimes with their own seeds in the file: --seed overrides them, as the link's own.
        Case{"markov_explicit_seeds",
             "regimes { delay { normal { mean_s: 0.1 stddev_s: 0.02 } seed: 7 } mean_dwell_s: 2 } "
             "regimes { delay { pareto { scale_s: 0.01 shape: 2 } seed: 8 } mean_dwell_s: 2 }",
             true},
        Case{"bernoulli_loss", kConst + " loss { bernoulli: 0.5 }", true},
        Case{"gilbert_elliott_loss",
             kConst + " loss { gilbert_elliott { p_good_to_bad: 0.5 p_bad_to_good: 0.5 "
                      "loss_good: 0.1 loss_bad: 0.9 } }",
             true},
        Case{"duplication", kConst + " duplicate_probability: 0.5", true}),
    [](const ::testing::TestParamInfo<Case>& p) { return std::string(p.param.name); });

TEST(SeedFollowsTheLinkSchedule, RegimeSwitchingFollowsTheSeed) {
  // Constant regimes: only the schedule is random. The first 10 switches (time and regime).
  const config::Scenario base = scenario(
      "regimes { delay { constant { delay_s: 0.1 } } mean_dwell_s: 0.5 } "
      "regimes { delay { constant { delay_s: 0.2 } } mean_dwell_s: 0.5 } "
      "regimes { delay { constant { delay_s: 0.3 } } mean_dwell_s: 0.5 }");
  const config::Scenario s1 = seeded(base, 1), s1b = seeded(base, 1), s2 = seeded(base, 2);
  for (const bool forward : {true, false}) {
    auto link = [&](const config::Scenario& sc) -> const netem::LinkConfig& {
      return forward ? sc.network.forward.link : sc.network.backward.link;
    };
    const std::vector<std::uint64_t> a = switches(link(s1), 10);
    ASSERT_EQ(a.size(), 10u);
    EXPECT_EQ(a, switches(link(s1b), 10));
    const std::vector<std::uint64_t> b = switches(link(s2), 10);
    EXPECT_NE(a.front(), b.front()) << "the first switch does not move with the seed";
    EXPECT_NE(a, b);
  }
}

TEST(SeedFollowsTheLinkSchedule, EveryRegimeGetsItsOwnNoiseSeed) {
  // Two identical noisy regimes per direction: four regime seeds, all different, as loaded and
  // after --seed, and --seed moves each of them.
  const std::string r = "regimes { delay { normal { mean_s: 0.1 stddev_s: 0.02 } } }";
  const config::Scenario base = scenario(r + " " + r);
  auto regime_seeds = [](const config::Scenario& sc) {
    std::vector<std::uint64_t> out;
    for (const auto* l : {&sc.network.forward.link, &sc.network.backward.link})
      for (const netem::RegimeConfig& rc : l->regimes) out.push_back(rc.delay.seed);
    return out;
  };
  for (const std::vector<std::uint64_t>& seeds :
       {regime_seeds(base), regime_seeds(seeded(base, 1)), regime_seeds(seeded(base, 2))}) {
    ASSERT_EQ(seeds.size(), 4u);
    EXPECT_EQ(std::set<std::uint64_t>(seeds.begin(), seeds.end()).size(), 4u);
  }
  const std::vector<std::uint64_t> one = regime_seeds(seeded(base, 1)),
                                   two = regime_seeds(seeded(base, 2));
  for (std::size_t k = 0; k < one.size(); ++k) EXPECT_NE(one[k], two[k]) << k;
}

}  // namespace
}  // namespace teleop
