// The laws beside the AFTC as two processes over Fast DDS through the netem shims on loopback
// (docs/controllers/): what a law needs beyond the state (the wave, the port energy) crosses the
// wire, each law keeps its property there, and a master and a slave configured with different
// laws refuse each other, naming both.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "pair_launcher.hpp"
#include "teleop/recording/recording.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::Side;
using teleop::testing::kCase1;
using teleop::testing::PairResult;
using teleop::testing::side_args;
using teleop::testing::system_domain;

fs::path fresh(const std::string& name) { return teleop::testing::fresh_dir("laws_pair", name); }

PairResult pair(const fs::path& d, int dom, const std::string& master_args,
                const std::string& slave_args) {
  const std::string common = "--quiet --wait-timeout 30 ";
  return teleop::testing::run_pair(
      side_args(TELEOP_SLAVE_BIN, kCase1, dom, d / "slave", common + slave_args),
      side_args(TELEOP_MASTER_BIN, kCase1, dom, d / "master", common + master_args), d);
}

TEST(LawsPair, DifferentLawsRefuseEachOtherNamingBoth) {
  const fs::path d = fresh("mismatch");
  const PairResult r =
      pair(d, system_domain(0), "--controller pd --duration 2", "--controller wave --duration 2");
  EXPECT_EQ(r.master, 2) << r.output();
  EXPECT_EQ(r.slave, 2) << r.output();
  // Each says what the other runs and what it runs itself.
  EXPECT_NE(r.master_log.find("controller wave"), std::string::npos) << r.output();
  EXPECT_NE(r.master_log.find("controller pd"), std::string::npos) << r.output();
  EXPECT_NE(r.slave_log.find("controller pd"), std::string::npos) << r.output();
  EXPECT_NE(r.slave_log.find("controller wave"), std::string::npos) << r.output();
}

// Each side's own recording of a run of `law`.
struct Recorded {
  PairResult r;
  teleop::recording::Contents master, slave;
};

Recorded run_law(const std::string& law, int dom, int seconds = 5) {
  const fs::path d = fresh(law);
  Recorded out;
  const std::string args = "--controller " + law + " --duration " + std::to_string(seconds);
  out.r = pair(d, dom, args, args);
  if (!out.r.ok()) return out;
  out.master = teleop::recording::read((d / "master" / "recording.mcap").string());
  out.slave = teleop::recording::read((d / "slave" / "recording.mcap").string());
  return out;
}

double max_abs(const teleop::recording::Contents& c, Side s,
               teleop::recording::Joints teleop::recording::SideRecord::*field) {
  double m = 0.0;
  for (const teleop::recording::StepRecord& st : c.steps)
    for (int j = 0; j < c.header.dof; ++j) m = std::max(m, std::abs((st.of(s).*field)[j]));
  return m;
}

TEST(LawsPair, WaveVariablesCrossTheWire) {
  const Recorded w = run_law("wave", system_domain(1));
  ASSERT_TRUE(w.r.ok()) << w.r.output();
  using R = teleop::recording::SideRecord;
  // Each side sent waves and used the other's: u reached the slave, v the master.
  EXPECT_GT(max_abs(w.master, Side::kMaster, &R::wave), 1e-3);
  EXPECT_GT(max_abs(w.slave, Side::kSlave, &R::wave_in), 1e-3);
  EXPECT_GT(max_abs(w.slave, Side::kSlave, &R::wave), 1e-3);
  EXPECT_GT(max_abs(w.master, Side::kMaster, &R::wave_in), 1e-3);
  EXPECT_EQ(max_abs(w.master, Side::kMaster, &R::energy), 0.0);  // not TDPA's
}

TEST(LawsPair, TdpaObservedEnergyIsNeverNegativeOnTheWire) {
  const Recorded t = run_law("tdpa", system_domain(2));
  ASSERT_TRUE(t.r.ok()) << t.r.output();
  using R = teleop::recording::SideRecord;
  for (const auto* c : {&t.master, &t.slave}) {
    const Side s = c == &t.master ? Side::kMaster : Side::kSlave;
    double lowest = INFINITY;
    for (const teleop::recording::StepRecord& st : c->steps)
      for (int j = 0; j < c->header.dof; ++j) lowest = std::min(lowest, st.of(s).energy_obs[j]);
    EXPECT_GE(lowest, 0.0) << teleop::to_string(s);
    EXPECT_GT(max_abs(*c, s, &R::energy), 0.0) << teleop::to_string(s);  // energy went in
    EXPECT_EQ(max_abs(*c, s, &R::wave), 0.0) << teleop::to_string(s);
  }
}

TEST(LawsPair, PdRunsAndConverges) {
  const Recorded p = run_law("pd", system_domain(3), 10);
  ASSERT_TRUE(p.r.ok()) << p.r.output();
  // pi/6 apart at the start; the spring pulls them together.
  double first = 0.0, last = 0.0;
  for (const teleop::recording::StepRecord& st : p.slave.steps) {
    const double e = std::abs(st.of(Side::kSlave).e[0]);
    if (st.t < 1.0) first = std::max(first, e);
    if (st.t >= 9.0) last = std::max(last, e);
  }
  EXPECT_GT(first, 0.4);
  EXPECT_LT(last, 0.5 * first);
}

}  // namespace
