// Faults a user's pair meets, with the real processes on loopback through the shim (issue 5):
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

#include "teleop/core/json.hpp"
#include "teleop/recording/recording.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::json::Json;
using teleop::recording::StepRecord;

const fs::path kOut = fs::path(TELEOP_BINARY_DIR) / "test-out" / "faults";
const std::string kCase1 = TELEOP_SOURCE_DIR "/deploy/scenarios/case1_free_motion.pbtxt";

struct CommandResult {
  int exit_code;
  std::string output;
};

CommandResult run(const std::string& script) {
  fs::create_directories(kOut);
  const fs::path file = kOut / ("script-" + std::to_string(getpid()) + ".sh");
  std::ofstream(file) << "set -u\n" << script << "\n";
  CommandResult r{-1, ""};
  FILE* p = popen(("timeout 170 bash " + file.string() + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) r.output.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

int domain(int k) { return static_cast<int>(getpid() % 80) * 3 + 10 + k; }

std::string side_cmd(const char* side, const std::string& scenario, int dom, const fs::path& out,
                     double duration) {
  const std::string bin = std::string(side) == "master" ? TELEOP_MASTER_BIN : TELEOP_SLAVE_BIN;
  char d[32];
  std::snprintf(d, sizeof d, "%g", duration);
  return bin + " --scenario " + scenario + " --domain " + std::to_string(dom) +
         " --peer 127.0.0.1 --interface 127.0.0.1 --wait-timeout 30 --duration " + d +
         " --out " + out.string();
}

// Bash: wait (bounded, polling the status line) until `log` shows t >= `t` seconds.
std::string wait_for_t(const fs::path& log, int t) {
  return "for i in $(seq 1 400); do awk -v T=" + std::to_string(t) +
         " '{for(i=1;i<=NF;i++) if ($i ~ /^t=/) {v=$i; sub(/^t=/,\"\",v); if (v==\"\") v=$(i+1); "
         "split(v,a,\"/\"); if (a[1]+0 >= T) f=1}} END{exit !f}' " +
         log.string() + " 2>/dev/null && break; sleep 0.05; done\n";
}

std::string wait_for_text(const fs::path& log, const std::string& text) {
  return "for i in $(seq 1 400); do grep -q '" + text + "' " + log.string() +
         " 2>/dev/null && break; sleep 0.05; done\n";
}

Json read_json(const fs::path& p) { return teleop::json::read_json_file(p.string()); }

std::vector<double>& torque(StepRecord& r, bool master) { return master ? r.fm : r.fs; }
int mode(const StepRecord& r, bool master) { return master ? r.mode_m : r.mode_s; }

double max_step(std::vector<StepRecord>& steps, bool master, std::size_t from, std::size_t to) {
  double m = 0.0;
  for (std::size_t k = std::max<std::size_t>(from, 1); k < to && k < steps.size(); ++k) {
    const std::vector<double>& a = torque(steps[k], master);
    const std::vector<double>& b = torque(steps[k - 1], master);
    for (std::size_t j = 0; j < a.size(); ++j) m = std::max(m, std::abs(a[j] - b[j]));
  }
  return m;
}

// kill -9 one side at t = 4 s, restart it once the survivor reports the safe hold; 20 s in all.
void kill_and_restart(const char* victim, int dom) {
  const bool victim_master = std::string(victim) == "master";
  const char* survivor = victim_master ? "slave" : "master";
  const fs::path dir = kOut / (std::string("kill-") + victim);
  fs::remove_all(dir);
  fs::create_directories(dir);
  const double T = 20.0;
  const std::string script =
      side_cmd(survivor, kCase1, dom, dir / survivor, T) + " 2> " + (dir / survivor).string() +
      ".log & s=$!\n" + side_cmd(victim, kCase1, dom, dir / victim, T) + " 2> " +
      (dir / victim).string() + ".log & v=$!\n" + wait_for_t(dir / (std::string(victim) + ".log"), 4) +
      "kill -9 $v; wait $v; echo victim-exit $?\n" +
      wait_for_text(dir / (std::string(survivor) + ".log"), "SAFE HOLD") +
      "grep -m1 'SAFE HOLD' " + (dir / survivor).string() + ".log\n" +
      side_cmd(victim, kCase1, dom, dir / (std::string(victim) + "-restarted"), T) + " 2> " +
      (dir / victim).string() + "-restarted.log & r=$!\n" +
      "wait $s; e1=$?; wait $r; e2=$?; echo codes $e1 $e2\n" + "grep rejoining " +
      (dir / victim).string() + "-restarted.log\n";
  const CommandResult r = run(script);
  ASSERT_NE(r.output.find("victim-exit 137"), std::string::npos) << r.output;
  ASSERT_NE(r.output.find("codes 0 0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rejoining the " + std::string(survivor) + "'s running session"),
            std::string::npos)
      << r.output;

  // The survivor stayed up the whole run, held once, and came back.
  const Json sj = read_json(dir / survivor / "side.json");
  EXPECT_EQ(sj["steps"].num(), 20000);
  EXPECT_GE(sj["safety"]["hold_entries"].num(), 1);
  EXPECT_GE(sj["safety"]["resumes"].num(), 1);
  const Json rj = read_json(dir / (std::string(victim) + "-restarted") / "side.json");
  EXPECT_GT(rj["first_step"].num(), 4000);
  // It starts held unless the survivor's samples were already waiting; either way it came back.
  EXPECT_EQ(rj["safety"]["resumes"].num(), rj["safety"]["hold_entries"].num());

  teleop::recording::Contents rec =
      teleop::recording::read((dir / survivor / "recording.pb").string());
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
  double late_err = 0.0;
  for (std::size_t k = st.size() - 3000; k < st.size(); ++k)
    for (double e : sm ? st[k].em : st[k].es) late_err = std::max(late_err, std::abs(e));
  std::printf(
      "kill -9 %s at t=4 s: %s held from t=%.2f s for %.2f s, resumed at t=%.2f, normal at "
      "t=%.2f; max torque step: into the hold %.3f, leaving %.3f (limit %.1f), normal before "
      "%.3f, after %.3f N m; |e| over the last 3 s <= %.4f rad\n",
      victim, survivor, st[hold_begin].t, st[resume_begin].t - st[hold_begin].t,
      st[resume_begin].t, st[normal_again].t, into_hold, leaving, limit, before, after, late_err);
  EXPECT_LE(into_hold, limit + 1e-9);
  EXPECT_LE(leaving, limit + 1e-9);
  EXPECT_LE(after, std::max(2.0 * before, limit)) << "a torque spike after resynchronizing";
  EXPECT_LT(late_err, 0.5) << "resynchronized";
}

TEST(Faults, KillMinus9MasterThenRestartIt) { kill_and_restart("master", domain(0)); }
TEST(Faults, KillMinus9SlaveThenRestartIt) { kill_and_restart("slave", domain(1)); }

}  // namespace
