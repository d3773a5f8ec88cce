// Faults a user's pair meets, with the real processes on loopback through the shim
// (docs/safety.md):
// kill -9 of either side and its restart (the survivor holds, the pair resynchronizes without a
// torque spike), heavy loss with outages, duplicates and reordering (bounded, each sample seen
// once and in order), SIGKILL and SIGTERM against the recording (nothing lost beyond the last
// flush; a complete file).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "command.hpp"
#include "pair_launcher.hpp"
#include "teleop/core/json.hpp"
#include "teleop/recording/recording.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::json::Json;
using teleop::recording::StepRecord;

const fs::path kOut = fs::path(TELEOP_BINARY_DIR) / "test-out" / "faults";
using namespace std::chrono_literals;
using teleop::testing::CommandResult;
using teleop::testing::kCase1;
using teleop::testing::PairResult;
using teleop::testing::Process;
using teleop::testing::run_shell;
using teleop::testing::system_domain;

// A side's command line: loopback, --wait-timeout 30 --duration `duration`, then `extra`.
std::vector<std::string> side_cmd(const char* side, const std::string& scenario, int dom,
                                  const fs::path& out, double duration,
                                  const std::string& extra = "") {
  const std::string bin = std::string(side) == "master" ? TELEOP_MASTER_BIN : TELEOP_SLAVE_BIN;
  char d[32];
  std::snprintf(d, sizeof d, "%g", duration);
  return teleop::testing::side_args(bin, scenario, dom, out,
                                    std::string("--wait-timeout 30 --duration ") + d + " " + extra);
}

// teleop-report on DIR's two sides into DIR/report (its stdout dropped, its stderr kept).
CommandResult report(const fs::path& dir) {
  return run_shell(std::string(TELEOP_REPORT_BIN) + " " + dir.string() + " --out " +
                   (dir / "report").string() + " > /dev/null");
}

Json read_json(const fs::path& p) { return teleop::json::read_json_file(p.string()); }

// An empty output directory for one test.
fs::path fresh_dir(const std::string& name) { return teleop::testing::fresh_dir("faults", name); }

const teleop::recording::SideRecord& of(const StepRecord& r, bool master) {
  return r.of(master ? teleop::Side::kMaster : teleop::Side::kSlave);
}
int mode(const StepRecord& r, bool master) { return static_cast<int>(of(r, master).mode); }

double max_step(std::vector<StepRecord>& steps, bool master, std::size_t from, std::size_t to) {
  double m = 0.0;
  for (std::size_t k = std::max<std::size_t>(from, 1); k < to && k < steps.size(); ++k) {
    const teleop::recording::Joints& a = of(steps[k], master).tau;
    const teleop::recording::Joints& b = of(steps[k - 1], master).tau;
    for (int j = 0; j < 2; ++j) m = std::max(m, std::abs(a[j] - b[j]));  // Case 1: 2 joints
  }
  return m;
}

constexpr double kKillRunS = 30.0;  // the kill-and-restart runs and their fault-free reference
constexpr double kLateS = 3.0;      // "late": the last 3 s

// Largest |e| of one side over the last kLateS of a recording.
double late_error(const std::vector<StepRecord>& st, bool master) {
  double m = 0.0;
  const double from = st.back().t - kLateS;
  for (const StepRecord& r : st)
    if (r.t > from)
      for (int j = 0; j < 2; ++j) m = std::max(m, std::abs(of(r, master).e[j]));
  return m;
}

// The same Case 1 pair of kKillRunS without a fault: each side's late |e| (master, slave). Run
// once and reused while its recordings are complete and newer than the binaries and the scenario
// (both kill tests compare against it; each networked run is real time).
std::pair<double, double> fault_free_late_error(int dom) {
  const fs::path dir = kOut / "fault-free";
  const auto fresh = [&](const char* side) {
    const fs::path rec = dir / side / "recording.mcap";
    std::error_code ec;
    const auto t = fs::last_write_time(rec, ec);
    if (ec) return false;
    for (const fs::path& dep :
         {fs::path(TELEOP_MASTER_BIN), fs::path(TELEOP_SLAVE_BIN), fs::path(kCase1)})
      if (fs::last_write_time(dep) > t) return false;
    const teleop::recording::Contents c = teleop::recording::read(rec.string());
    return c.complete && c.steps.size() == static_cast<std::size_t>(std::lround(kKillRunS * 1000));
  };
  if (!fresh("master") || !fresh("slave")) {
    fresh_dir("fault-free");
    const PairResult r = teleop::testing::run_pair(
        side_cmd("slave", kCase1, dom, dir / "slave", kKillRunS, "--quiet"),
        side_cmd("master", kCase1, dom, dir / "master", kKillRunS, "--quiet"), dir, 170s);
    EXPECT_TRUE(r.ok()) << r.output();
    std::printf("fault-free reference pair run (%g s)\n", kKillRunS);
  } else {
    std::printf("fault-free reference pair reused from %s\n", dir.string().c_str());
  }
  const auto m = teleop::recording::read((dir / "master" / "recording.mcap").string());
  const auto s = teleop::recording::read((dir / "slave" / "recording.mcap").string());
  if (m.steps.empty() || s.steps.empty()) return {NAN, NAN};
  return {late_error(m.steps, true), late_error(s.steps, false)};
}

// kill -9 one side at t = 4 s, restart it once the survivor reports the safe hold; kKillRunS in
// all.
void kill_and_restart(const char* victim, int dom) {
  const bool victim_master = std::string(victim) == "master";
  const char* survivor = victim_master ? "slave" : "master";
  const auto [free_m, free_s] = fault_free_late_error(dom);
  const fs::path dir = fresh_dir(std::string("kill-") + victim);
  const double T = kKillRunS;
  const std::string restarted = std::string(victim) + "-restarted";
  const fs::path survivor_log = dir / (std::string(survivor) + ".log");
  const fs::path victim_log = dir / (std::string(victim) + ".log");
  const fs::path restarted_log = dir / (restarted + ".log");
  const auto logs = [&] {
    return "--- " + survivor_log.string() + ":\n" + teleop::testing::slurp(survivor_log) + "--- " +
           victim_log.string() + ":\n" + teleop::testing::slurp(victim_log) + "--- " +
           restarted_log.string() + ":\n" + teleop::testing::slurp(restarted_log);
  };
  Process s(side_cmd(survivor, kCase1, dom, dir / survivor, T), survivor_log);
  Process v(side_cmd(victim, kCase1, dom, dir / victim, T), victim_log);
  teleop::testing::wait_for_status_t(victim_log, 4, 20s);
  v.signal(SIGKILL);
  const int victim_exit = v.wait(10s);
  teleop::testing::wait_for_text(survivor_log, "SAFE HOLD", 20s);
  Process again(side_cmd(victim, kCase1, dom, dir / restarted, T), restarted_log);
  const int survivor_exit = s.wait(170s);
  const int restarted_exit = again.wait(30s);
  ASSERT_EQ(victim_exit, 137) << logs();
  ASSERT_EQ(survivor_exit, 0) << logs();
  ASSERT_EQ(restarted_exit, 0) << logs();
  EXPECT_NE(teleop::testing::slurp(restarted_log)
                .find("rejoining the " + std::string(survivor) + "'s running session"),
            std::string::npos)
      << logs();

  // The survivor stayed up the whole run, held once, and came back.
  const Json sj = read_json(dir / survivor / "side.json");
  EXPECT_EQ(sj["steps"].num(), std::lround(T * 1000));
  EXPECT_GE(sj["safety"]["hold_entries"].num(), 1);
  EXPECT_GE(sj["safety"]["resumes"].num(), 1);
  // DDS saw it too: the requested deadline was missed (the liveliness lease, as long, may or
  // may not expire before the restarted side's writer appears; printed).
  EXPECT_GE(sj["safety"]["dds_deadline_missed"].num(), 1);
  std::printf("DDS on the %s: deadline missed %.0f, liveliness lost %.0f\n", survivor,
              sj["safety"]["dds_deadline_missed"].num(), sj["safety"]["dds_liveliness_lost"].num());
  const Json rj = read_json(dir / (std::string(victim) + "-restarted") / "side.json");
  EXPECT_GT(rj["first_step"].num(), 4000);
  // It starts held unless the survivor's samples were already waiting; either way it came back.
  EXPECT_EQ(rj["safety"]["resumes"].num(), rj["safety"]["hold_entries"].num());

  teleop::recording::Contents rec =
      teleop::recording::read((dir / survivor / "recording.mcap").string());
  ASSERT_TRUE(rec.complete);
  std::vector<StepRecord>& st = rec.steps;
  const bool sm = !victim_master;  // the survivor is the master
  std::size_t hold_begin = 0, resume_begin = 0, normal_again = 0;
  for (std::size_t k = 1; k < st.size(); ++k) {
    if (!hold_begin && mode(st[k], sm) == 1) hold_begin = k;
    if (hold_begin && !resume_begin && mode(st[k], sm) == 2) resume_begin = k;
    if (resume_begin && !normal_again && mode(st[k], sm) == 0) normal_again = k;
  }
  ASSERT_GT(hold_begin, 0u);
  ASSERT_GT(resume_begin, hold_begin);
  ASSERT_GT(normal_again, resume_begin);
  const double limit = 0.2;  // safety.max_torque_step_nm (default)
  const double into_hold = max_step(st, sm, hold_begin, resume_begin);
  const double leaving = max_step(st, sm, resume_begin, normal_again);
  const double before = max_step(st, sm, 2000, hold_begin);  // undisturbed control, 2 s on
  const double after = max_step(st, sm, normal_again, st.size());
  // Resynchronized: over the last 3 s (about 20 s after the survivor resumed, long enough for a
  // fresh pair to converge) |e| is what the pair achieves without the fault, up to kResyncMargin.
  // The margin is how far another noise realization moves that figure: teleop-sim in packet mode
  // (which reproduces the networked pair: master / slave 0.0039 / 0.0047 rad with the scenario's
  // seeds, 0.0039 / 0.0046 on the wire), Case 1 for 30 s with --seed 1 .. 10, every step, gives
  // a last-3-s max |e| of 0.0015 .. 0.0051 rad on the master and 0.0017 .. 0.0047 on the slave:
  // worst over best 3.4 and 2.8. The restarted pair is such another realization (it restarts
  // from another state), so 3.5x.
  constexpr double kResyncMargin = 3.5;
  const double late_err = late_error(st, sm);
  const double free_err = sm ? free_m : free_s;
  const double bound = kResyncMargin * free_err;
  std::printf(
      "%s over the last %g s: max |e| %.4f rad with the kill, %.4f without (ratio %.2f); "
      "bound %.4f rad (%.1f x the fault-free figure)\n",
      survivor, kLateS, late_err, free_err, late_err / free_err, bound, kResyncMargin);
  std::printf(
      "kill -9 %s at t=4 s: %s held from t=%.2f s for %.2f s, resumed at t=%.2f, normal at "
      "t=%.2f; max torque step: into the hold %.3f, leaving %.3f (limit %.1f), normal before "
      "%.3f, after %.3f N m; |e| over the last 3 s <= %.4f rad\n",
      victim, survivor, st[hold_begin].t, st[resume_begin].t - st[hold_begin].t, st[resume_begin].t,
      st[normal_again].t, into_hold, leaving, limit, before, after, late_err);
  EXPECT_LE(into_hold, limit + 1e-9);
  EXPECT_LE(leaving, limit + 1e-9);
  EXPECT_LE(after, std::max(2.0 * before, limit)) << "a torque spike after resynchronizing";
  ASSERT_TRUE(std::isfinite(free_err) && free_err > 0.0) << "no fault-free reference";
  EXPECT_LT(late_err, bound) << "not resynchronized: the late error is not the fault-free pair's";
}

// Case 1 with `network` replaced.
fs::path scenario_with_network(const std::string& name, const std::string& network) {
  std::string text = teleop::testing::slurp(kCase1);
  const std::size_t a = text.find("\nnetwork {");
  const std::size_t b = text.find("\n}\n", a);
  text.replace(a + 1, b + 2 - (a + 1), network);
  fs::create_directories(kOut);
  const fs::path p = kOut / (name + ".pbtxt");
  std::ofstream(p) << text;
  return p;
}

TEST(Faults, HalfTheDatagramsLostOutagesDuplicatesAndReordering) {
  // Through the shims: 50 % Bernoulli loss, 10 % duplicates and independent reordering both
  // ways, and a 3 s outage in each direction (forward at 5 s, backward at 12 s).
  const fs::path sc = scenario_with_network("lossy", R"(network {
  forward  { paper_jitter { base_s: 0.4 amplitude_s: 0.3 omega_rad_s: 2 } seed: 1
             loss { bernoulli: 0.5 } duplicate_probability: 0.1 reorder: INDEPENDENT
             outage { start_s: 5 duration_s: 3 } }
  backward { paper_jitter { base_s: 0.3 amplitude_s: 0.2 omega_rad_s: 3 } seed: 2
             loss { bernoulli: 0.5 } duplicate_probability: 0.1 reorder: INDEPENDENT
             outage { start_s: 12 duration_s: 3 } }
  channel: PACKET
}
)");
  const fs::path dir = fresh_dir("lossy");
  const int dom = system_domain(2);
  const PairResult r = teleop::testing::run_pair(
      side_cmd("slave", sc.string(), dom, dir / "slave", 20, "--quiet"),
      side_cmd("master", sc.string(), dom, dir / "master", 20, "--quiet"), dir, 170s);
  ASSERT_TRUE(r.ok()) << r.output();
  const CommandResult rep = report(dir);
  ASSERT_EQ(rep.exit_code, 0) << rep.output;
  const Json m = read_json(dir / "report" / "aftc-networked" / "metrics.json");
  EXPECT_TRUE(m["bounded"].b);
  EXPECT_TRUE(fs::exists(dir / "report" / "safety.png")) << "the holds are drawn";
  for (const char* side : {"master", "slave"}) {
    const Json j = read_json(dir / side / "side.json");
    EXPECT_EQ(j["controller_seq_violations"].num(), 0) << side;
    EXPECT_GT(j["shim"]["duplicated"].num(), 500) << side;
    EXPECT_NEAR(j["loss_in"].num(), 0.5 + 0.5 * 3.0 / 20.0, 0.04) << side;  // 3 s of 20 all lost
    EXPECT_GE(j["safety"]["hold_entries"].num(), 1) << side << ": the outage holds";
    EXPECT_EQ(j["safety"]["hold_entries"].num(), j["safety"]["resumes"].num()) << side;
    std::printf(
        "%s: %.0f datagrams in, %.0f dropped by the shim (loss %.3f), %.0f duplicated, %.0f "
        "samples accepted, %.0f rejected as old_seq, controller saw 0 repeats/regressions "
        "(%.0f); held %.0f times for %.2f s\n",
        side, j["shim"]["datagrams"].num(), j["shim"]["dropped"].num(), j["loss_in"].num(),
        j["shim"]["duplicated"].num(), j["samples_received"].num() - j["samples_rejected"].num(),
        j["rejected"]["old_seq"].num(), j["controller_seq_violations"].num(),
        j["safety"]["hold_entries"].num(), j["safety"]["hold_s"].num());
  }
  // Each side's recording: the remote sample in use never goes back.
  for (const char* side : {"master", "slave"}) {
    const teleop::recording::Contents c =
        teleop::recording::read((dir / side / "recording.mcap").string());
    double last = -1;
    std::size_t back = 0;
    for (const StepRecord& st : c.steps) {
      const double seq = of(st, std::string(side) == "master").remote_seq;
      back += seq < last;
      last = std::max(last, seq);
    }
    EXPECT_EQ(back, 0u) << side;
  }
  std::printf(
      "lossy run: bounded, rms_error_late %.4f rad, safe hold master %.2f s, slave %.2f s\n",
      m["rms_error_late_rad"].num(), m["safe_hold_s"]["master"].num(),
      m["safe_hold_s"]["slave"].num());
}

// A short link with an outage (docs/safety.md#the-watchdogs-age): the slave's automatic
// watchdog is the forward link's largest delay (0.2 s) plus 0.5 s, said so in side.json, and its
// hold begins within that age of the last sample before the outage, not 2.5 s later (the 2 s
// clamp plus 0.5 s, the age before the watchdog was derived from the link).
TEST(Faults, AShortLinksOutageHoldsWithinTheDerivedWatchdogAge) {
  constexpr double kOutageStart = 4.0, kOutageS = 3.0, kDerived = 0.2 + 0.5;
  const fs::path sc = scenario_with_network("short-outage", R"(network {
  channel: PACKET
  forward  { uniform { lo_s: 0.05 hi_s: 0.2 } loss { bernoulli: 0.05 } seed: 1
             outage { start_s: 4 duration_s: 3 } }
  backward { uniform { lo_s: 0.05 hi_s: 0.2 } loss { bernoulli: 0.05 } seed: 2 }
}
)");
  const fs::path dir = fresh_dir("short-outage");
  const int dom = system_domain(3);
  const PairResult r = teleop::testing::run_pair(
      side_cmd("slave", sc.string(), dom, dir / "slave", 9, "--quiet"),
      side_cmd("master", sc.string(), dom, dir / "master", 9, "--quiet"), dir, 120s);
  ASSERT_TRUE(r.ok()) << r.output();
  const Json j = read_json(dir / "slave" / "side.json");
  EXPECT_DOUBLE_EQ(j["safety"]["watchdog_age_s"].num(), kDerived);
  EXPECT_EQ(j["safety"]["watchdog_age_source"].str,
            "automatic: the forward link's uniform upper end 0.2 s + 0.5 s margin");
  const teleop::recording::Contents c =
      teleop::recording::read((dir / "slave" / "recording.mcap").string());
  std::size_t hold = 0;
  while (hold < c.steps.size() && !(c.steps[hold].t >= kOutageStart && mode(c.steps[hold], false) == 1))
    ++hold;
  ASSERT_LT(hold, c.steps.size()) << "the outage never held the slave";
  const StepRecord& h = c.steps[hold];
  const double age = of(h, false).age;  // the sample in use's age when the hold began
  const double last_send = h.t - age;   // the last sample that came before the outage
  std::size_t back = hold;
  while (back < c.steps.size() && mode(c.steps[back], false) != 0) ++back;
  std::printf(
      "short link (uniform 50-200 ms, 5 %% loss, %.0f s outage at %.0f s): watchdog %.3f s (%s); "
      "last sample sent at %.3f s, hold at %.3f s: %.3f s on stale data after the outage began; "
      "held (and resumed) until %.3f s\n",
      kOutageS, kOutageStart, j["safety"]["watchdog_age_s"].num(),
      j["safety"]["watchdog_age_source"].str.c_str(), last_send, h.t, h.t - kOutageStart,
      back < c.steps.size() ? c.steps[back].t : -1.0);
  EXPECT_LE(last_send, kOutageStart);
  EXPECT_GE(last_send, kOutageStart - 0.3) << "the last samples before the outage did not come";
  EXPECT_GT(age, kDerived);
  EXPECT_LE(age, kDerived + 0.02) << "the hold began late";
  EXPECT_LE(h.t - kOutageStart, kDerived + 0.02);
  EXPECT_EQ(j["safety"]["hold_entries"].num(), j["safety"]["resumes"].num());
  EXPECT_GE(j["safety"]["hold_s"].num(), kOutageS - kDerived + 0.05 - 0.1);
}

TEST(Recording, SigkillLosesAtMost100MsAndTheTailIsReported) {
  const fs::path dir = fresh_dir("sigkill");
  const int dom = system_domain(3);
  Process s(side_cmd("slave", kCase1, dom, dir / "slave", 12), dir / "slave.log");
  Process m(side_cmd("master", kCase1, dom, dir / "master", 12, "--quiet"), dir / "master.log");
  teleop::testing::wait_for_status_t(dir / "slave.log", 5, 20s);
  const long long kill_ns = teleop::testing::realtime_now_ns();
  s.signal(SIGKILL);
  const int killed = s.wait(10s);
  const int master_exit = m.wait(150s);
  const CommandResult rep = report(dir);
  ASSERT_EQ(killed, 137) << s.output();
  ASSERT_EQ(master_exit, 0) << m.output();
  const teleop::recording::Contents c =
      teleop::recording::read((dir / "slave" / "recording.mcap").string());
  EXPECT_FALSE(c.complete);
  ASSERT_FALSE(c.steps.empty());
  const double t_kill = static_cast<double>(kill_ns - c.header.start_unix_ns) * 1e-9;
  const double lost = t_kill - c.steps.back().t;
  std::printf(
      "SIGKILL at t=%.3f s: the recording reads back to t=%.3f s (%zu steps%s), %.1f ms "
      "lost\n",
      t_kill, c.steps.back().t, c.steps.size(), c.truncated ? ", truncated tail" : "", lost * 1e3);
  EXPECT_GT(t_kill, 4.9);
  EXPECT_LE(lost, 0.100);
  EXPECT_GE(lost, -0.01);
  // The steps are contiguous up to there, and teleop-report reads it, saying so.
  for (std::size_t k = 1; k < c.steps.size(); ++k)
    ASSERT_NEAR(c.steps[k].t - c.steps[k - 1].t, 0.001, 1e-9) << k;
  EXPECT_EQ(rep.exit_code, 0) << rep.output;
  // Killed between two records or inside one: either way the report says it did not end cleanly.
  EXPECT_NE(rep.output.find("the slave's recording is"), std::string::npos) << rep.output;
  EXPECT_NE(rep.output.find("did not end cleanly"), std::string::npos) << rep.output;
}

TEST(Recording, SigtermClosesTheFileComplete) {
  const fs::path dir = fresh_dir("sigterm");
  const int dom = system_domain(4);
  Process s(side_cmd("slave", kCase1, dom, dir / "slave", 12, "--quiet"), dir / "slave.log");
  Process m(side_cmd("master", kCase1, dom, dir / "master", 12), dir / "master.log");
  teleop::testing::wait_for_status_t(dir / "master.log", 3, 20s);
  m.signal(SIGTERM);
  const int master_exit = m.wait(30s);
  const int slave_exit = s.wait(150s);
  ASSERT_EQ(master_exit, 130) << m.output();
  ASSERT_EQ(slave_exit, 0) << s.output();
  const teleop::recording::Contents c =
      teleop::recording::read((dir / "master" / "recording.mcap").string());
  EXPECT_TRUE(c.complete);
  EXPECT_FALSE(c.truncated);
  const Json j = read_json(dir / "master" / "side.json");
  EXPECT_EQ(static_cast<double>(c.steps.size()), j["steps"].num());
  EXPECT_TRUE(fs::exists(dir / "master" / "metrics.json"));
  std::printf("SIGTERM at t=%.2f s: exit 130, footer written, %zu steps, side.json agrees\n",
              c.steps.empty() ? 0.0 : c.steps.back().t, c.steps.size());
}

TEST(Faults, KillMinus9MasterThenRestartIt) { kill_and_restart("master", system_domain(0)); }
TEST(Faults, KillMinus9SlaveThenRestartIt) { kill_and_restart("slave", system_domain(1)); }

}  // namespace

namespace {

// A side whose plant diverges at once (the slave's true masses 1e-9 kg): its supervisor refuses
// the absurd, then non-finite, own state and holds to the end (latched); it never publishes a
// non-finite sample, so the master rejects none (without the check the slave put over a thousand
// NaN samples on the wire and ended "done", exit 0). Its last line and side.json say what
// happened, and it exits 1. The master's data stop: it holds and ends its run.
TEST(Faults, ADivergingPlantHoldsIsCountedAndNeverPublishesANonFiniteSample) {
  const fs::path dir = fresh_dir("diverging");
  std::string text = teleop::testing::slurp(kCase1);
  const std::string plant = "plant   { mass_kg: [1.3, 1.2]";
  const std::size_t at = text.find(plant);
  ASSERT_NE(at, std::string::npos) << "Case 1's slave plant line";
  text.replace(at, plant.size(), "plant   { mass_kg: [1e-9, 1e-9]");
  const fs::path sc = dir / "diverging.pbtxt";
  std::ofstream(sc) << text;
  const int dom = system_domain(5);
  const PairResult r =
      teleop::testing::run_pair(side_cmd("slave", sc.string(), dom, dir / "slave", 5),
                                side_cmd("master", sc.string(), dom, dir / "master", 5), dir, 120s);
  EXPECT_EQ(r.slave, 1) << r.output();
  EXPECT_EQ(r.master, 0) << r.output();
  // The last line, the run's summary, says what happened.
  const std::string last = r.slave_log.substr(r.slave_log.rfind('\n', r.slave_log.size() - 2) + 1);
  EXPECT_EQ(last.find("slave: done, 5000 steps"), 0u) << last;
  EXPECT_NE(last.find("; fault at t = 0.0"), std::string::npos) << last;
  EXPECT_NE(last.find("its own state was not finite or absurd; safe hold from then on"),
            std::string::npos)
      << last;
  const Json s = read_json(dir / "slave" / "side.json");
  ASSERT_EQ(s["fault"].type, Json::Type::kObject) << "side.json names the fault";
  EXPECT_EQ(s["fault"]["reason"].str, "its own state was not finite or absurd");
  EXPECT_LT(s["fault"]["t_s"].num(), 0.01);
  EXPECT_GE(s["fault"]["steps"].num(), 4990) << "held to the end";
  EXPECT_GE(s["fault"]["samples_not_published"].num(), 4900) << "its diverged state stays home";
  const Json m = read_json(dir / "master" / "side.json");
  EXPECT_EQ(m["samples_rejected"].num(), 0) << "no non-finite sample reached the master";
  EXPECT_GE(m["safety"]["hold_entries"].num(), 1) << "the master holds when the data stop";
  EXPECT_EQ(m["fault"].type, Json::Type::kNull);
  // The slave's recording: the safe hold from the fault on.
  const teleop::recording::Contents c =
      teleop::recording::read((dir / "slave" / "recording.mcap").string());
  ASSERT_GT(c.steps.size(), 4000u);
  EXPECT_EQ(c.steps.back().of(teleop::Side::kSlave).mode, 1.0);
  std::printf(
      "diverging slave: fault at t = %.3f s, %.0f fault steps, %.0f samples not published; "
      "master rejected %.0f, held %.2f s\n",
      s["fault"]["t_s"].num(), s["fault"]["steps"].num(), s["fault"]["samples_not_published"].num(),
      m["samples_rejected"].num(), m["safety"]["hold_s"].num());
}

}  // namespace
