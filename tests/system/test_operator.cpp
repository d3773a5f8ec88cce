// The operator at a console, as a user runs it (docs/controller.md#the-operator-at-a-console):
// teleop-master and teleop-slave as processes on loopback with a scenario that has
// operator.console, and teleop-console playing a scripted reference. From both recordings:
// the stale input's fade, the emergency stop's holds on both sides and the engage without a
// jump, each over at least 10 trials; the figures are printed for the notes. One pair run for
// all of them, in one TEST.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "pair_launcher.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/scenario/console.hpp"
#include "test_env.hpp"

namespace {

namespace fs = std::filesystem;
using namespace teleop;
using namespace teleop::testing;

const std::string kDrive = TELEOP_SOURCE_DIR "/deploy/scenarios/drive.pbtxt";
constexpr double kH = 0.001;
constexpr double kQ0 = 0.5235987755982988;

// Ten stale gaps, then ten emergency stops: each trial 3 s, from t = 1 s.
//   stale trial: engaged and moving; at +1.5 s nothing is sent for 0.3 s; then sending again.
//   stop trial:  stop at +0 (disengaged), released at +0.6, engaged at +1.2, moving to +3.
constexpr int kTrials = 10;
constexpr double kStaleStart = 1.0, kStopStart = kStaleStart + 3.0 * kTrials;
constexpr double kScriptEnd = kStopStart + 3.0 * kTrials;

void write_script(const fs::path& path) {
  std::ofstream out(path);
  out << "t,q_1,q_2,engaged,stop,present\n";
  for (int i = 0; i <= static_cast<int>(kScriptEnd / 0.01); ++i) {
    const double t = i * 0.01;
    bool engaged = t >= kStaleStart, stop = false, present = true;
    if (t >= kStaleStart && t < kStopStart) {
      const double u = std::fmod(t - kStaleStart, 3.0);
      present = !(u >= 1.5 && u < 1.8);
    } else if (t >= kStopStart) {
      const double u = std::fmod(t - kStopStart, 3.0);
      stop = u < 0.6;
      engaged = u >= 1.2;
    }
    const double a = 0.2 * std::sin(2.0 * M_PI * 0.5 * t);
    char line[160];
    std::snprintf(line, sizeof line, "%.3f,%.6f,%.6f,%d,%d,%d\n", t, kQ0 + a, kQ0 - a, engaged,
                  stop, present);
    out << line;
  }
}

struct Stats {
  std::vector<double> v;
  double min() const { return *std::min_element(v.begin(), v.end()); }
  double max() const { return *std::max_element(v.begin(), v.end()); }
  double median() const {
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    return s[s.size() / 2];
  }
  std::string text(const char* unit, double scale) const {
    char b[128];
    std::snprintf(b, sizeof b, "n %zu, min %.3g, median %.3g, max %.3g %s", v.size(),
                  min() * scale, median() * scale, max() * scale, unit);
    return b;
  }
};

bool has(double flags, unsigned bit) {
  return std::isfinite(flags) && (static_cast<unsigned>(flags) & bit) != 0;
}

class Operator : public ::testing::Test {
 protected:
  // One run for every test of this file (each trial is a part of the same script).
  static void SetUpTestSuite() {
    dir_ = new fs::path(fresh_dir("system", "operator"));
    const fs::path script = *dir_ / "script.csv";
    write_script(script);
    const int domain = system_domain(0);
    // A short link (20 ms each way) so the slave's hold time is the stop's, not the delay's.
    const fs::path net = *dir_ / "short.pbtxt";
    std::ofstream(net) << "network { channel: PACKET forward { constant { delay_s: 0.02 } } "
                          "backward { constant { delay_s: 0.02 } } }\n";
    const std::string extra = "--duration " + std::to_string(kScriptEnd + 1.0) +
                              " --network " + net.string() + " --no-realtime -q";
    Process console({TELEOP_CONSOLE_BIN, "--csv", script.string(), "--domain",
                     std::to_string(domain), "--master", "127.0.0.1", "--interface",
                     "127.0.0.1", "-q"},
                    *dir_ / "console.log");
    const PairResult r =
        run_pair(side_args(TELEOP_SLAVE_BIN, kDrive, domain, *dir_ / "slave", extra),
                 side_args(TELEOP_MASTER_BIN, kDrive, domain, *dir_ / "master", extra), *dir_,
                 std::chrono::seconds(200));
    console_exit_ = console.wait(std::chrono::seconds(20));
    pair_ = new PairResult(r);
    if (r.ok()) {
      master_ = new recording::Contents(recording::read((*dir_ / "master/recording.mcap").string()));
      slave_ = new recording::Contents(recording::read((*dir_ / "slave/recording.mcap").string()));
    }
  }
  static void TearDownTestSuite() {
    delete master_;
    delete slave_;
    delete pair_;
    delete dir_;
  }
  void SetUp() override {
    ASSERT_TRUE(pair_->ok()) << pair_->output();
    ASSERT_EQ(console_exit_, 0) << slurp(*dir_ / "console.log");
  }
  const recording::SideRecord& m(std::size_t k) const {
    return master_->steps[k].of(Side::kMaster);
  }
  // The slave's step at the master's step index k's time (-1 when it has none).
  long slave_index(double t) const {
    const auto& st = slave_->steps;
    if (st.empty()) return -1;
    const long k = std::lround((t - st.front().t) / kH);
    return k >= 0 && k < static_cast<long>(st.size()) ? k : -1;
  }

  void check_stale();
  void check_stop();
  void check_engage();
  void check_recorded();

  static fs::path* dir_;
  static PairResult* pair_;
  static int console_exit_;
  static recording::Contents* master_;
  static recording::Contents* slave_;
};
fs::path* Operator::dir_ = nullptr;
PairResult* Operator::pair_ = nullptr;
int Operator::console_exit_ = -1;
recording::Contents* Operator::master_ = nullptr;
recording::Contents* Operator::slave_ = nullptr;

// Stale input: from the step the input turned stale (no input for stale_after_s = 0.1 s) to the
// first step with F_h = 0 (the fade done): at most ramp_s = 50 ms.
void Operator::check_stale() {
  Stats fade, since_last;
  const auto& st = master_->steps;
  for (std::size_t k = 1; k < st.size(); ++k) {
    if (st[k].t < kStaleStart || st[k].t >= kStopStart) continue;
    const bool was_fresh = has(m(k - 1).op_flags, scenario::kConsoleFresh);
    const bool fresh = has(m(k).op_flags, scenario::kConsoleFresh);
    if (!was_fresh || fresh || m(k - 1).op_scale < 1.0) continue;  // a coupled hand let go
    std::size_t z = k;
    while (z < st.size() && m(z).op_scale > 0.0) ++z;
    ASSERT_LT(z, st.size());
    double fh = 0.0;
    for (double v : m(z).tau_ext) fh = std::max(fh, std::abs(v));
    EXPECT_EQ(fh, 0.0) << "t = " << st[z].t;
    fade.v.push_back(st[z].t - st[k].t);
    since_last.v.push_back(st[z].t - st[k].t + m(k).op_age);
  }
  ASSERT_GE(fade.v.size(), static_cast<std::size_t>(kTrials));
  std::printf("stale: input stale -> F_h = 0: %s\n", fade.text("ms", 1e3).c_str());
  std::printf("stale: last input arrived -> F_h = 0: %s\n", since_last.text("ms", 1e3).c_str());
  EXPECT_LE(fade.max(), 0.050 + 1.5 * kH);
}

// Emergency stop: from the master's step that received it (the input's stop first seen) to the
// master's first step in the safe hold, and to the slave's (through the master's sample flags,
// over the 20 ms link). The stop holds until released and engaged again.
void Operator::check_stop() {
  Stats to_master, to_slave, held;
  const auto& st = master_->steps;
  for (std::size_t k = 1; k < st.size(); ++k) {
    if (!has(m(k).op_flags, scenario::kConsoleStopPressed) ||
        has(m(k - 1).op_flags, scenario::kConsoleStopPressed))
      continue;
    std::size_t a = k;
    while (a < st.size() && m(a).mode != 1.0) ++a;
    ASSERT_LT(a, st.size());
    to_master.v.push_back(st[a].t - st[k].t);
    long b = slave_index(st[k].t);
    ASSERT_GE(b, 0);
    while (b < static_cast<long>(slave_->steps.size()) &&
           slave_->steps[static_cast<std::size_t>(b)].of(Side::kSlave).mode != 1.0)
      ++b;
    ASSERT_LT(b, static_cast<long>(slave_->steps.size()));
    to_slave.v.push_back(slave_->steps[static_cast<std::size_t>(b)].t - st[k].t);
    // Held while the latch holds: until the engage after the release.
    std::size_t e = a;
    while (e < st.size() && has(m(e).op_flags, scenario::kConsoleStopLatched)) {
      EXPECT_EQ(m(e).mode, 1.0) << "t = " << st[e].t;
      ++e;
    }
    held.v.push_back(st[e < st.size() ? e : st.size() - 1].t - st[k].t);
  }
  ASSERT_GE(to_master.v.size(), static_cast<std::size_t>(kTrials));
  std::printf("stop: master received -> master holds: %s\n", to_master.text("ms", 1e3).c_str());
  std::printf("stop: master received -> slave holds: %s\n", to_slave.text("ms", 1e3).c_str());
  std::printf("stop: latched (held) for: %s\n", held.text("ms", 1e3).c_str());
  EXPECT_LE(to_master.max(), 0.050);
  EXPECT_LE(to_slave.max(), 0.050);
  // Released (stop 0, disengaged) 0.6 s after the stop: the latch waits for the engage at 1.2 s.
  EXPECT_GE(held.min(), 1.1);
}

// Engage: the reference is re-anchored at the master's pose and the coupling fades in, so the
// first engaged step's |F_h| is below 0.1 N m.
void Operator::check_engage() {
  Stats first, peak50;
  const auto& st = master_->steps;
  for (std::size_t k = 1; k < st.size(); ++k) {
    if (!has(m(k).op_flags, scenario::kConsoleActive) ||
        has(m(k - 1).op_flags, scenario::kConsoleActive))
      continue;
    double f = 0.0;
    for (int j = 0; j < 2; ++j) f = std::max(f, std::abs(m(k).tau_ext[static_cast<std::size_t>(j)]));
    first.v.push_back(f);
    double p = 0.0;
    for (std::size_t i = k; i < std::min(st.size(), k + 50); ++i)
      for (int j = 0; j < 2; ++j)
        p = std::max(p, std::abs(m(i).tau_ext[static_cast<std::size_t>(j)]));
    peak50.v.push_back(p);
    // Re-anchored: the reference in effect is the master's pose at that step.
    for (int j = 0; j < 2; ++j)
      EXPECT_NEAR(m(k).q_ref[static_cast<std::size_t>(j)], m(k).q[static_cast<std::size_t>(j)],
                  1e-12);
  }
  ASSERT_GE(first.v.size(), static_cast<std::size_t>(2 * kTrials));
  std::printf("engage: first engaged step max|F_h|: %s\n", first.text("N m", 1.0).c_str());
  std::printf("engage: max|F_h| over its first 50 ms: %s\n", peak50.text("N m", 1.0).c_str());
  EXPECT_LT(first.max(), 0.1);
}

// The console's input was in the master's recording at every step, and side.json counted it.
void Operator::check_recorded() {
  const std::string side = slurp(*dir_ / "master/side.json");
  EXPECT_NE(side.find("\"console\": {"), std::string::npos) << side;
  EXPECT_NE(side.find("\"foreign\": 0"), std::string::npos) << side;
  std::size_t with_input = 0;
  for (std::size_t k = 0; k < master_->steps.size(); ++k)
    if (std::isfinite(m(k).op_age)) ++with_input;
  EXPECT_GT(with_input, master_->steps.size() * 9 / 10);
}

// One run of the pair for every check (CTest runs each TEST in a process of its own).
TEST_F(Operator, StaleInputEmergencyStopAndEngageOverTenTrialsEach) {
  {
    SCOPED_TRACE("stale input fades the coupling to zero within 50 ms");
    check_stale();
  }
  {
    SCOPED_TRACE("the emergency stop holds both sides within 50 ms of the master receiving it");
    check_stop();
  }
  {
    SCOPED_TRACE("engaging does not jump");
    check_engage();
  }
  {
    SCOPED_TRACE("the master records the input and counts it");
    check_recorded();
  }
}

// teleop-console's bad input: said, exit 2, before any DDS traffic.
TEST(ConsoleCli, ABadScriptIsAUsageError) {
  const fs::path dir = fresh_dir("system", "console_cli");
  struct Case {
    const char* text;
    const char* says;
  };
  for (const Case& c : {Case{"t,x\n0,1\n", "no column q_1"},
                        Case{"t,q_1\n0,1\n0,2\n", "row 2 (after the header): t must be finite and increase"},
                        Case{"t,q_1,stop\n0,1,2\n", "stop must be 0 or 1"},
                        Case{"t,q_1\n0,nan\n", "q_1 must be finite"},
                        Case{"t,q_1,q_3\n0,1,1\n", "column 'q_3'"}}) {
    const fs::path csv = dir / "bad.csv";
    std::ofstream(csv) << c.text;
    Process p({TELEOP_CONSOLE_BIN, "--csv", csv.string()}, dir / "console.log");
    EXPECT_EQ(p.wait(std::chrono::seconds(20)), 2) << c.text;
    EXPECT_NE(p.output().find(c.says), std::string::npos) << p.output();
  }
  Process none({TELEOP_CONSOLE_BIN}, dir / "none.log");
  EXPECT_EQ(none.wait(std::chrono::seconds(20)), 2);
  EXPECT_NE(none.output().find("give --pad or --csv FILE"), std::string::npos) << none.output();
}

}  // namespace
