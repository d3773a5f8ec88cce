// A real Case 1 pair on loopback against an unauthenticated participant on its domain
// (teleop-intruder, security off: the default), and against its own peer leaving
// (docs/design.md#the-wire, docs/safety.md):
// - one plausible sample with seq 10^12, a plausible stream ahead of the real master at 1 kHz
//   for 5 s, foreign SessionInfo digests mid-run, 10 000 mutated samples: none reaches the
//   slave's controller, each is counted under its reason, the pair's outcome is the run's
//   without the attack;
// - SIGINT / SIGTERM of either side: the survivor holds within 50 ms of learning it, not on the
//   age watchdog 2.5 s later.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "pair_launcher.hpp"
#include "teleop/core/json.hpp"
#include "teleop/recording/recording.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::json::Json;
using namespace std::chrono_literals;
using teleop::testing::kCase1;
using teleop::testing::PairResult;
using teleop::testing::Process;
using teleop::testing::system_domain;

const fs::path kOut = fs::path(TELEOP_BINARY_DIR) / "test-out" / "hostile";
constexpr double kDuration = 15.0;  // s; the late window is t >= 10 s

// A side's command line: loopback, --wait-timeout 30, kDuration.
std::vector<std::string> side_cmd(const char* side, int dom, const fs::path& out) {
  const std::string bin = std::string(side) == "master" ? TELEOP_MASTER_BIN : TELEOP_SLAVE_BIN;
  char d[32];
  std::snprintf(d, sizeof d, "%g", kDuration);
  return teleop::testing::side_args(bin, kCase1, dom, out,
                                    std::string("--wait-timeout 30 --duration ") + d);
}

struct PairRun {
  PairResult pair;
  std::string intruder;  // its stdout and stderr
  Json master, slave;    // side.json
  double slave_late_rms = NAN, master_late_rms = NAN;
};

// A Case 1 pair; the intruder (when `intruder` is not empty) runs to its end once the master's
// status line shows t >= 3 s.
PairRun run_pair(const std::string& name, int dom, const std::vector<std::string>& intruder) {
  const fs::path dir = teleop::testing::fresh_dir("hostile", name);
  Process slave(side_cmd("slave", dom, dir / "slave"), dir / "slave.log");
  Process master(side_cmd("master", dom, dir / "master"), dir / "master.log");
  PairRun r;
  if (!intruder.empty()) {
    teleop::testing::wait_for_status_t(dir / "master.log", 3, 30s);
    Process i(intruder, dir / "intruder.log");
    i.wait(120s);
    r.intruder = i.output();
  }
  r.pair.master = master.wait(170s);
  r.pair.slave = slave.wait(30s);
  r.pair.master_log = master.output();
  r.pair.slave_log = slave.output();
  const auto read = [&](const char* side) {
    return teleop::json::read_json_file((dir / side / "side.json").string());
  };
  r.master = read("master");
  r.slave = read("slave");
  r.master_late_rms =
      teleop::json::read_json_file((dir / "master" / "metrics.json").string())["rms_error_late_rad"]
          .num();
  r.slave_late_rms =
      teleop::json::read_json_file((dir / "slave" / "metrics.json").string())["rms_error_late_rad"]
          .num();
  return r;
}

std::vector<std::string> intruder(int dom, const std::string& args) {
  std::vector<std::string> a = {TELEOP_INTRUDER_BIN, "--domain", std::to_string(dom)};
  for (std::string& w : teleop::testing::split_args(args)) a.push_back(std::move(w));
  return a;
}

// The slave's run without any intruder, once per test binary (networked runs are real time).
const PairRun& baseline() {
  static const PairRun r = run_pair("baseline", system_domain(0), {});
  return r;
}

// "As without the attack": the late RMS error of a networked Case 1 run varies from run to run
// with the scheduling of the two processes (the delays themselves are seeded): 0.0113-0.0116 rad
// for the slave and 0.0074-0.0075 rad for the master on a quiet machine (15 s runs, late window
// 10-15 s), but a baseline of 0.0307 rad once on a loaded one, with the attacked run at 0.0115.
// The slave that lost its master to a forged seq ended at 0.70 rad. So the check is one-sided
// (an attack can only make it worse) against 1.4 times the baseline plus 1 mrad, or the
// networked tests' 0.05 rad when that is larger: 14 times below the failure. No hold is the
// sharper check.
void expect_as_baseline(const PairRun& r, const char* what) {
  const PairRun& b = baseline();
  ASSERT_TRUE(b.pair.ok()) << b.pair.output();
  const auto limit = [](double base) { return std::max(1.4 * base + 0.001, 0.05); };
  EXPECT_LE(r.slave_late_rms, limit(b.slave_late_rms)) << what;
  EXPECT_LE(r.master_late_rms, limit(b.master_late_rms)) << what;
  EXPECT_EQ(r.slave["safety"]["hold_entries"].num(), 0) << what << ": the slave held";
  EXPECT_EQ(r.master["safety"]["hold_entries"].num(), 0) << what << ": the master held";
  std::printf(
      "%s: late rms error slave %.4f rad (baseline %.4f), master %.4f (%.4f); holds "
      "slave %.0f, master %.0f\n",
      what, r.slave_late_rms, b.slave_late_rms, r.master_late_rms, b.master_late_rms,
      r.slave["safety"]["hold_entries"].num(), r.master["safety"]["hold_entries"].num());
}

std::string reasons(const Json& side) {
  std::string s;
  for (const auto& [k, v] : side["rejected"].object) {
    if (v.num() > 0) s += " " + k + " " + std::to_string(static_cast<long long>(v.num()));
  }
  return s.empty() ? " none" : s;
}

TEST(Hostile, OneSampleWithSeqTenToTheTwelve) {
  const int dom = system_domain(1);
  const PairRun r = run_pair("seq-jump", dom, intruder(dom, "--mode seq-jump"));
  ASSERT_TRUE(r.pair.ok()) << r.pair.output();
  ASSERT_NE(r.intruder.find("seq-jump: wrote seq 10^12"), std::string::npos) << r.intruder;
  EXPECT_GE(r.slave["rejected"]["foreign_writer"].num(), 1) << "the forged sample was counted";
  EXPECT_EQ(r.slave["rejected"]["old_seq"].num(), 0) << "genuine samples were refused";
  EXPECT_EQ(r.slave["controller_seq_violations"].num(), 0);
  std::printf("seq 10^12: slave rejected%s\n", reasons(r.slave).c_str());
  expect_as_baseline(r, "seq 10^12");
}

TEST(Hostile, APlausibleStreamAheadOfTheMasterAt1kHzFor5s) {
  const int dom = system_domain(1);
  const PairRun r =
      run_pair("stream", dom, intruder(dom, "--mode stream --rate 1000 --seconds 5 --ahead 1000"));
  ASSERT_TRUE(r.pair.ok()) << r.pair.output();
  const std::size_t at = r.intruder.find("stream: wrote ");
  ASSERT_NE(at, std::string::npos) << r.intruder;
  const double written = std::stod(r.intruder.substr(at + 14));
  EXPECT_GT(written, 4000);
  // The slave's shim delays and reorders the intruder's datagrams like the master's (the reader
  // then drops those older than one it delivered), so a part of them reaches the endpoint; every
  // one that did was refused as foreign.
  EXPECT_GT(r.slave["rejected"]["foreign_writer"].num(), 1000);
  EXPECT_EQ(r.slave["rejected"]["old_seq"].num(), 0);
  // 0 accepted: the sample in use at each step of the slave's recording is never ahead of the
  // step (the intruder's seq was 1000 ahead of the master's) nor at its position + 0.3 rad.
  const double accepted = r.slave["samples_received"].num() - r.slave["samples_rejected"].num();
  const double master_sent = r.master["steps"].num();
  const teleop::recording::Contents c =
      teleop::recording::read((kOut / "stream" / "slave" / "recording.mcap").string());
  std::int64_t ahead_steps = 0;
  for (std::size_t k = 0; k < c.steps.size(); ++k)
    ahead_steps += c.steps[k].of(teleop::Side::kSlave).remote_seq > static_cast<double>(k);
  EXPECT_EQ(ahead_steps, 0) << "steps that used a forged sample";
  EXPECT_LE(accepted, master_sent);
  std::printf(
      "stream: intruder wrote %.0f, slave rejected%s; accepted %.0f (the master sent "
      "%.0f); steps that used a forged sample: %lld\n",
      written, reasons(r.slave).c_str(), accepted, master_sent,
      static_cast<long long>(ahead_steps));
  expect_as_baseline(r, "plausible stream");
}

TEST(Hostile, ForeignSessionInfoMidRunChangesNothing) {
  const int dom = system_domain(1);
  const PairRun r = run_pair("session", dom, intruder(dom, "--mode session"));
  ASSERT_TRUE(r.pair.ok()) << r.pair.output();
  ASSERT_NE(r.intruder.find("summary: session digests 3"), std::string::npos) << r.intruder;
  EXPECT_GE(r.slave["foreign_sessions"].num(), 3);
  EXPECT_EQ(r.slave["peer_adoptions"].num(), 0);
  EXPECT_EQ(r.master["peer_adoptions"].num(), 0);
  EXPECT_EQ(r.slave["steps"].num(), kDuration * 1000);
  EXPECT_EQ(r.master["steps"].num(), kDuration * 1000);
  // The same start on both sides, as agreed before the intruder spoke.
  const auto start = [&](const char* side) {
    return teleop::recording::read((kOut / "session" / side / "recording.mcap").string())
        .header.start_unix_ns;
  };
  EXPECT_EQ(start("master"), start("slave"));
  const std::size_t at = r.intruder.find("real start ");
  ASSERT_NE(at, std::string::npos);
  EXPECT_EQ(std::stoll(r.intruder.substr(at + 11)), start("slave"));
  std::printf(
      "foreign SessionInfo x3: slave ignored %.0f, master %.0f; both ran %.0f steps from "
      "the same start\n",
      r.slave["foreign_sessions"].num(), r.master["foreign_sessions"].num(),
      r.slave["steps"].num());
  expect_as_baseline(r, "foreign SessionInfo");
}

TEST(Hostile, FuzzCampaignOf10000MutatedSamples) {
  const int dom = system_domain(1);
  const PairRun r =
      run_pair("fuzz", dom, intruder(dom, "--mode fuzz --count 10000 --rate 2000 --seed 7"));
  ASSERT_TRUE(r.pair.ok()) << r.pair.output();
  ASSERT_NE(r.intruder.find("fuzz: wrote 10000"), std::string::npos) << r.intruder;
  // As for the stream, the shim's reordering loses a part before the endpoint; every one that
  // reached it was refused for its writer, before any value check (the value checks' counts are
  // test_endpoint's campaign through the pinned writer).
  EXPECT_GT(r.slave["rejected"]["foreign_writer"].num(), 2000);
  EXPECT_EQ(r.slave["samples_rejected"].num(), r.slave["rejected"]["foreign_writer"].num());
  EXPECT_EQ(r.slave["controller_seq_violations"].num(), 0);
  const double accepted = r.slave["samples_received"].num() - r.slave["samples_rejected"].num();
  std::printf("fuzz 10000: slave received %.0f, rejected%s, accepted %.0f (the master sent %.0f)\n",
              r.slave["samples_received"].num(), reasons(r.slave).c_str(), accepted,
              r.master["steps"].num());
  expect_as_baseline(r, "fuzz campaign");
}

// The last line of a side's stderr log.
std::string last_line(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// SIGINT or SIGTERM to one side at t = 4 s: the survivor learns it from the middleware (the
// shutdown sample or the writer's unmatch) and holds within 50 ms of that.
void peer_exit(const char* victim, const char* signal, int dom) {
  const bool victim_master = std::string(victim) == "master";
  const char* survivor = victim_master ? "slave" : "master";
  const std::string name = std::string("exit-") + victim + "-" + signal;
  const fs::path dir = teleop::testing::fresh_dir("hostile", name);
  const fs::path vlog = dir / (std::string(victim) + ".log");
  Process sp(side_cmd(survivor, dom, dir / survivor), dir / (std::string(survivor) + ".log"));
  Process vp(side_cmd(victim, dom, dir / victim), vlog);
  teleop::testing::wait_for_status_t(vlog, 4, 30s);
  vp.signal(std::string(signal) == "INT" ? SIGINT : SIGTERM);
  const int victim_exit = vp.wait(30s);
  const int survivor_exit = sp.wait(170s);
  ASSERT_EQ(victim_exit, 130) << vp.output();
  ASSERT_EQ(survivor_exit, 0) << sp.output();
  const Json v = teleop::json::read_json_file((dir / victim / "side.json").string());
  const Json s = teleop::json::read_json_file((dir / survivor / "side.json").string());
  ASSERT_TRUE((v["stopped"].type == Json::Type::kObject))
      << "the victim's side.json names its signal";
  EXPECT_EQ(v["stopped"]["signal"].str, std::string("SIG") + signal);
  ASSERT_TRUE((s["peer_gone"].type == Json::Type::kObject)) << survivor << " never noticed";
  const double exit_to_notice_ms =
      (s["peer_gone"]["unix_ns"].num() - v["stopped"]["unix_ns"].num()) * 1e-6;
  const double notice_to_hold_ms = s["peer_gone"]["hold_after_notice_ms"].num();
  std::printf(
      "%s %s at t = %.3f s: the %s learnt it after %.1f ms (%s), held %.2f ms later "
      "(age watchdog: %.0f ms)\n",
      signal, victim, s["peer_gone"]["t_s"].num() - exit_to_notice_ms * 1e-3, survivor,
      exit_to_notice_ms, s["peer_gone"]["reason"].str.c_str(), notice_to_hold_ms,
      s["safety"]["watchdog_age_s"].num() * 1e3);
  // The last lines say how each side's run ended: the victim when and by what (no late
  // figure: its run ended before the late window), the survivor that the peer went and how long
  // it held, with side.json's figures.
  const std::string victim_last = last_line(vlog);
  const std::string survivor_last = last_line(dir / (std::string(survivor) + ".log"));
  char want[160];
  const double victim_t = (v["first_step"].num() + v["steps"].num() - 1) * 1e-3;  // its last step
  std::snprintf(want, sizeof want, "%s: interrupted at t = %.1f s by SIG%s, ", victim, victim_t,
                signal);
  EXPECT_EQ(victim_last.rfind(want, 0), 0u) << want << "\n" << victim_last;
  if (victim_t < 10.0) {  // always, unless it joined late
    EXPECT_EQ(victim_last.find("rms_error_late"), std::string::npos) << victim_last;
  }
  EXPECT_EQ(survivor_last.rfind(std::string(survivor) + ": done, ", 0), 0u) << survivor_last;
  std::snprintf(want, sizeof want,
                "; the %s went at t = %.1f s (%s) and this side held for %.1f s, "
                "to the end of its run",
                victim, s["peer_gone"]["t_s"].num(), s["peer_gone"]["reason"].str.c_str(),
                s["peer_gone"]["held_s"].num());
  EXPECT_NE(survivor_last.find(want), std::string::npos) << want << "\n" << survivor_last;
  // It held from about the notice (or its own first step, joining late) to the end of the run.
  EXPECT_NEAR(s["peer_gone"]["held_s"].num(),
              kDuration - std::max(s["peer_gone"]["t_s"].num(), s["first_step"].num() * 1e-3), 0.1);
  EXPECT_TRUE(s["peer_gone"]["held_to_end"].b);
  EXPECT_GE(s["safety"]["hold_entries"].num(), 1);
  EXPECT_GE(notice_to_hold_ms, 0.0);
  EXPECT_LE(notice_to_hold_ms, 50.0);
  // Long before the age watchdog (2.5 s) would have fired.
  EXPECT_GE(exit_to_notice_ms, 0.0);
  EXPECT_LE(exit_to_notice_ms + notice_to_hold_ms, 1000.0);
}

TEST(PeerExit, SigintMaster) { peer_exit("master", "INT", system_domain(2)); }
TEST(PeerExit, SigtermMaster) { peer_exit("master", "TERM", system_domain(2)); }
TEST(PeerExit, SigintSlave) { peer_exit("slave", "INT", system_domain(2)); }
TEST(PeerExit, SigtermSlave) { peer_exit("slave", "TERM", system_domain(2)); }

}  // namespace
