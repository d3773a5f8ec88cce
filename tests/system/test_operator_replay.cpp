// teleop-sim --operator-from (docs/controller.md#replaying-a-session): a networked pair on
// loopback driven by a console for 15 s, then its master's recorded console input replayed
// offline, with the same law and the run's recorded packet delays (as deploy/demo.sh replays),
// and with another law; also the refusals (a slave's recording, a scenario without a console).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>

#include "command.hpp"
#include "pair_launcher.hpp"
#include "teleop/core/json.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/transport/console.hpp"
#include "teleop/transport/sample.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::Side;
using teleop::testing::PairResult;
using teleop::testing::run_shell;
using teleop::testing::side_args;
using teleop::testing::system_domain;

const std::string kSim = TELEOP_SIM_BIN;
// The demo's replay tolerance (docs/results.md, "Networked run against its offline replay"): the
// RMS difference of the errors at most 10 % of the networked run's RMS error.
constexpr double kReplayTolerance = 0.10;

fs::path fresh(const std::string& name) {
  return teleop::testing::fresh_dir("operator_replay", name);
}

fs::path write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
  return p;
}

// deploy/scenarios/drive.pbtxt when the checkout has it; else the same idea written here: Case 1's
// plants, a console's coupling with defaults, 30-60 ms delays both ways.
std::string drive_scenario(const fs::path& dir) {
  const fs::path drive = TELEOP_SOURCE_DIR "/deploy/scenarios/drive.pbtxt";
  if (fs::exists(drive)) return drive.string();
  std::string text = teleop::testing::slurp(teleop::testing::kCase1);
  const std::size_t net = text.find("network {");
  const std::size_t net_end = text.find("\n}\n", net);
  text = text.substr(0, net) +
         "network {\n"
         "  forward  { uniform { lo_s: 0.03 hi_s: 0.06 } seed: 1 }\n"
         "  backward { uniform { lo_s: 0.03 hi_s: 0.06 } seed: 2 }\n"
         "  channel: PACKET\n}\n" +
         text.substr(net_end + 3);
  const std::size_t name = text.find("name: \"case1_free_motion\"");
  text.replace(name, 25, "name: \"drive_test\"");
  text += "operator { console { } }\n";
  return write(dir / "drive_test.pbtxt", text).string();
}

// The console: a scripted person publishing at 100 Hz from this process. Released for the first
// second after a master matched, then engaged, both joints following 0.3 sin(2 pi 0.25 t) rad.
class ScriptedConsole {
 public:
  explicit ScriptedConsole(int domain) {
    teleop::transport::ConsoleOptions o;
    o.domain = domain;
    // As the master's reader: peer 127.0.0.1 (its --console-peer default), on the loopback (the
    // sides run with --interface 127.0.0.1, and the master's console participant with it).
    o.peers = {"127.0.0.1"};
    o.interfaces = {"127.0.0.1"};
    writer_ = std::make_unique<teleop::transport::ConsoleWriter>(o);
    thread_ = std::thread([this] { loop(); });
  }
  ~ScriptedConsole() {
    stop_ = true;
    thread_.join();
  }
  std::uint64_t published() const { return writer_->published(); }

 private:
  void loop() {
    using clock = std::chrono::steady_clock;
    auto next = clock::now();
    clock::time_point matched{};
    bool have_match = false;
    while (!stop_) {
      next += std::chrono::milliseconds(10);
      std::this_thread::sleep_until(next);
      if (!have_match) {
        if (writer_->matched() == 0) continue;
        have_match = true;
        matched = clock::now();
      }
      const double tau = std::chrono::duration<double>(clock::now() - matched).count();
      const double a = tau < 1.0 ? 0.0 : 0.3 * std::sin(2.0 * M_PI * 0.25 * (tau - 1.0));
      const double q[2] = {a, a};
      writer_->publish(q, 2, tau < 1.0 ? 0u : teleop::transport::kInputEngaged);
    }
  }
  std::unique_ptr<teleop::transport::ConsoleWriter> writer_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// One side's q per step k = round(t / h).
using Track = std::map<long, teleop::recording::Joints>;
struct Tracks {
  Track q[2], e[2];
};
Tracks tracks(const teleop::recording::Contents& c) {
  Tracks t;
  const double h = c.header.step_s;
  for (const auto& s : c.steps)
    for (Side side : {Side::kMaster, Side::kSlave})
      if (s.has(side)) {
        t.q[static_cast<int>(side)][std::lround(s.t / h)] = s.of(side).q;
        t.e[static_cast<int>(side)][std::lround(s.t / h)] = s.of(side).e;
      }
  return t;
}

struct Diff {
  double max = 0.0, rms_diff = 0.0, rms_ref = 0.0;
  long steps = 0;
  double ratio() const { return rms_ref > 0 ? rms_diff / rms_ref : 0.0; }
};
// a against b over the steps both hold, 2 joints; rms_ref is a's RMS (about a0 when given).
Diff diff(const Track& a, const Track& b, const teleop::recording::Joints* a0 = nullptr) {
  Diff d;
  double sd = 0.0, sr = 0.0;
  for (const auto& [k, qa] : a) {
    const auto it = b.find(k);
    if (it == b.end()) continue;
    for (int j = 0; j < 2; ++j) {
      const double x = qa[static_cast<std::size_t>(j)] - it->second[static_cast<std::size_t>(j)];
      const double r =
          qa[static_cast<std::size_t>(j)] - (a0 ? (*a0)[static_cast<std::size_t>(j)] : 0.0);
      d.max = std::max(d.max, std::abs(x));
      sd += x * x;
      sr += r * r;
    }
    ++d.steps;
  }
  if (d.steps) {
    d.rms_diff = std::sqrt(sd / (2.0 * static_cast<double>(d.steps)));
    d.rms_ref = std::sqrt(sr / (2.0 * static_cast<double>(d.steps)));
  }
  return d;
}

double late_rms(const fs::path& dir) {
  return teleop::json::read_json_file((dir / "metrics.json").string())["rms_error_late_rad"].num();
}

// The networked run, once for the tests below (15 s and its replays take about 40 s).
struct Session {
  fs::path dir, scenario;
  PairResult pair;
  std::uint64_t published = 0;
};
const Session& session() {
  static const Session s = [] {
    Session out;
    out.dir = fresh("session");
    out.scenario = drive_scenario(out.dir);
    const int dom = system_domain(0);
    const std::string extra = "--quiet --wait-timeout 30 --duration 15";
    ScriptedConsole console(dom);
    out.pair = teleop::testing::run_pair(
        side_args(TELEOP_SLAVE_BIN, out.scenario.string(), dom, out.dir / "run" / "slave", extra),
        side_args(TELEOP_MASTER_BIN, out.scenario.string(), dom, out.dir / "run" / "master", extra),
        out.dir);
    out.published = console.published();
    // deploy/demo.sh's replay network: each direction the delays and drops its receiver's shim
    // recorded (slave: forward, master: backward).
    write(out.dir / "replay-network.pbtxt",
          "network {\n  channel: PACKET\n"
          "  forward { trace_file: \"run/slave/packets_in.csv\" reorder: INDEPENDENT }\n"
          "  backward { trace_file: \"run/master/packets_in.csv\" reorder: INDEPENDENT }\n}\n");
    return out;
  }();
  return s;
}

// One test: the pair runs once (gtest_discover_tests runs each test in a process of its own).
TEST(OperatorReplay, SameLawReproducesTheNetworkedRunAnotherLawDiffersBadInputRefused) {
  const Session& s = session();
  ASSERT_TRUE(s.pair.ok()) << s.pair.output();
  ASSERT_GT(s.published, 1000u) << "the console published too little";
  const fs::path d = s.dir;
  const std::string net = (d / "replay-network.pbtxt").string();

  // Same law (the recorded scenario's), the run's packet delays.
  const teleop::testing::CommandResult same =
      run_shell(kSim + " --operator-from " + (d / "run").string() + " --network " + net +
                " --out " + (d / "replay-same").string() + " -q");
  ASSERT_EQ(same.exit_code, 0) << same.output;
  EXPECT_NE(same.output.find("in the scenario it ran"), std::string::npos) << same.output;
  EXPECT_NE(same.output.find("duration"), std::string::npos) << same.output;

  const auto m = teleop::recording::read((d / "run" / "master" / "recording.mcap").string());
  const auto sl = teleop::recording::read((d / "run" / "slave" / "recording.mcap").string());
  const auto rep = teleop::recording::read((d / "replay-same" / "recording.mcap").string());
  // The console acted in the networked run: steps with the coupling active.
  long active = 0;
  for (const auto& st : m.steps)
    if (static_cast<unsigned>(st.of(Side::kMaster).op_flags) & 16u) ++active;
  ASSERT_GT(active, 8000) << "the coupling was active in too few of the master's steps";
  // ... and in the replay, the same input at the same steps.
  long same_in = 0, compared = 0;
  {
    std::map<long, const teleop::recording::SideRecord*> rk;
    for (const auto& st : rep.steps) rk[std::lround(st.t / 0.001)] = &st.of(Side::kMaster);
    for (const auto& st : m.steps) {
      const auto it = rk.find(std::lround(st.t / 0.001));
      if (it == rk.end()) continue;
      ++compared;
      if (it->second->op_in[0] == st.of(Side::kMaster).op_in[0] &&
          it->second->op_flags == st.of(Side::kMaster).op_flags)
        ++same_in;
    }
  }
  EXPECT_GT(compared, 14000);
  EXPECT_EQ(same_in, compared) << "the replay's master saw another console input";

  const Tracks net_m = tracks(m), net_s = tracks(sl), r = tracks(rep);
  const int M = static_cast<int>(Side::kMaster), S = static_cast<int>(Side::kSlave);
  const teleop::recording::Joints q0m = net_m.q[M].begin()->second;
  const teleop::recording::Joints q0s = net_s.q[S].begin()->second;
  const Diff qm = diff(net_m.q[M], r.q[M], &q0m), qs = diff(net_s.q[S], r.q[S], &q0s);
  const Diff em = diff(net_m.e[M], r.e[M]), es = diff(net_s.e[S], r.e[S]);
  std::printf(
      "same law: max |q_net - q_replay| master %.4g rad, slave %.4g rad; RMS %.4g / %.4g rad "
      "(motion RMS %.4g / %.4g rad); RMS e difference / RMS e: master %.2f %%, slave %.2f %% "
      "(%ld, %ld steps)\n",
      qm.max, qs.max, qm.rms_diff, qs.rms_diff, qm.rms_ref, qs.rms_ref, 100 * em.ratio(),
      100 * es.ratio(), qm.steps, qs.steps);
  EXPECT_GT(qm.steps, 14000);
  EXPECT_GT(qs.steps, 14000);
  // Within the demo's replay tolerance: the errors' RMS difference, and the motion's.
  EXPECT_LE(em.ratio(), kReplayTolerance);
  EXPECT_LE(es.ratio(), kReplayTolerance);
  EXPECT_LE(qm.ratio(), kReplayTolerance);
  EXPECT_LE(qs.ratio(), kReplayTolerance);

  // Another law on the same input and delays: it runs and it is another trajectory.
  const teleop::testing::CommandResult pd =
      run_shell(kSim + " --operator-from " + (d / "run").string() + " --network " + net +
                " --controller pd --out " + (d / "replay-pd").string() + " -q");
  ASSERT_EQ(pd.exit_code, 0) << pd.output;
  const auto rpd = teleop::recording::read((d / "replay-pd" / "recording.mcap").string());
  const Tracks p = tracks(rpd);
  const Diff pqs = diff(net_s.q[S], p.q[S], &q0s);
  const double late_same = late_rms(d / "replay-same"), late_pd = late_rms(d / "replay-pd");
  std::printf(
      "pd replay: max |q_s,net - q_s,pd| %.4g rad, RMS %.4g rad; rms_error_late: networked "
      "law's replay %.4g rad, pd %.4g rad\n",
      pqs.max, pqs.rms_diff, late_same, late_pd);
  EXPECT_TRUE(std::isfinite(late_pd));
  EXPECT_GT(pqs.rms_diff, 3.0 * qs.rms_diff) << "another law gave the same slave trajectory";

  // The refusals, exit 2 naming the problem: a slave's recording; a scenario without a console.
  const teleop::testing::CommandResult slave =
      run_shell(kSim + " --operator-from " + (d / "run" / "slave").string() + " --out " +
                (d / "refused-slave").string() + " -q");
  EXPECT_EQ(slave.exit_code, 2) << slave.output;
  EXPECT_NE(slave.output.find("not a master's recording"), std::string::npos) << slave.output;

  const teleop::testing::CommandResult no_console =
      run_shell(kSim + " --operator-from " + (d / "run").string() + " --scenario " +
                teleop::testing::kCase1 + " --out " + (d / "refused-case1").string() + " -q");
  EXPECT_EQ(no_console.exit_code, 2) << no_console.output;
  EXPECT_NE(no_console.output.find("no operator.console"), std::string::npos) << no_console.output;
}

}  // namespace
