// The paper's cases through teleop-sim as a user runs it: exit codes, metrics.json, determinism,
// bad input, teleop-bounds and teleop-report on the outputs.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "command.hpp"
#include "pair_launcher.hpp"
#include "teleop/core/csv.hpp"
#include "teleop/core/json.hpp"
#include "teleop/recording/recording.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::json::Json;
using teleop::testing::run_shell;
using teleop::testing::slurp;

const std::string kScenarios = TELEOP_SOURCE_DIR "/deploy/scenarios/";
const fs::path kOut = fs::path(TELEOP_BINARY_DIR) / "test-out" / "system";

using teleop::testing::CommandResult;

// Runs teleop-sim and returns its metrics.json.
Json simulate(const std::string& scenario, const std::string& controller, const std::string& name,
              const std::string& extra = "") {
  const fs::path dir = kOut / name;
  fs::remove_all(dir);
  const CommandResult r =
      run_shell(std::string(TELEOP_SIM_BIN) + " --scenario " + kScenarios + scenario +
                " --controller " + controller + " --out " + dir.string() + " " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return teleop::json::read_json_file((dir / "metrics.json").string());
}

// trajectory.csv of a run: per row, t and the columns whose names start with `prefix`.
std::vector<std::vector<double>> csv_columns(const std::string& name, const std::string& prefix) {
  const teleop::csv::Table t = teleop::csv::read((kOut / name / "trajectory.csv").string());
  std::vector<std::size_t> cols;
  for (std::size_t c = 0; c < t.header.size(); ++c)
    if (t.header[c].rfind(prefix, 0) == 0) cols.push_back(c);
  std::vector<std::vector<double>> rows;
  for (const std::vector<double>& v : t.rows) {
    std::vector<double> picked{v[0]};
    for (std::size_t c : cols) picked.push_back(v[c]);
    rows.push_back(std::move(picked));
  }
  return rows;
}

// Largest |e| over joints and sides in trajectory.csv rows with t0 <= t <= t1; NaN if any is NaN.
double max_error_between(const std::string& name, double t0, double t1) {
  double worst = 0.0;
  for (const char* prefix : {"e_m_", "e_s_"}) {
    for (const std::vector<double>& row : csv_columns(name, prefix)) {
      if (row[0] < t0 || row[0] > t1) continue;
      for (std::size_t c = 1; c < row.size(); ++c) {
        if (std::isnan(row[c])) return NAN;
        worst = std::max(worst, std::abs(row[c]));
      }
    }
  }
  return worst;
}

TEST(Case1, AftcConvergesAndFtcChattersMore) {
  const Json a = simulate("case1_free_motion.pbtxt", "aftc", "case1-aftc", "--seed 1");
  const Json f = simulate("case1_free_motion.pbtxt", "ftc", "case1-ftc", "--seed 1");
  EXPECT_TRUE(a["bounded"].b);
  EXPECT_TRUE(f["bounded"].b);
  EXPECT_EQ(a["controller"].str, "aftc");
  EXPECT_DOUBLE_EQ(a["late_from_s"].num(), 10.0);
  EXPECT_DOUBLE_EQ(a["duration_s"].num(), 30.0);
  EXPECT_LE(a["rms_error_late_rad"].num(), 0.03);
  EXPECT_GE(f["torque_tv_rate_nm_per_s"].num(), 3.0 * a["torque_tv_rate_nm_per_s"].num());
  // The run really had the paper's jitter: delays around 0.7 s and 0.6 s with spread.
  EXPECT_GT(a["delay_fwd_ms"]["p99"].num(), a["delay_fwd_ms"]["p50"].num() + 200);
  EXPECT_NEAR(a["delay_fwd_ms"]["p50"].num(), 700, 60);
  EXPECT_NEAR(a["delay_bwd_ms"]["p50"].num(), 600, 60);
}

// The bounds on the cases' errors below come from what the controller achieves, not from
// divergence. teleop-sim is deterministic, so with the scenario's own seeds (1 and 2) each figure
// is fixed; the margin is what a different noise realization moves it by: measured with
// `teleop-sim --scenario deploy/scenarios/<file> --controller <c> [--seed N]`, the default seeds
// and --seed 1 .. 10, max |e| over both sides and joints in trajectory.csv. Each bound is 1.5x to
// 2x the default seeds' figure and above the worst of the ten other seeds, so a change that only
// redraws the noise passes, one that makes the controller markedly worse does not.

TEST(Case2, BoundedWhileTheOperatorPushesAndReconvergesAfter) {
  // max |e| for 15 s <= t <= 25 s (the push): AFTC 0.0723 rad (seeds 1..10: 0.021 .. 0.1195),
  // FTC 0.1858 (0.014 .. 0.1858, the default seeds are the worst). Bounds 0.15 (2.1x) and 0.30
  // (1.6x).
  for (const char* c : {"aftc", "ftc"}) {
    const std::string name = std::string("case2-") + c;
    const Json m = simulate("case2_human_operator.pbtxt", c, name);
    EXPECT_TRUE(m["bounded"].b) << c;
    const double during = max_error_between(name, 15.0, 25.0);
    const double bound = std::string(c) == "aftc" ? 0.15 : 0.30;
    std::printf("case 2 %s: max |e| while the operator pushes %.4f rad (bound %.2f)\n", c, during,
                bound);
    EXPECT_LT(during, bound) << c << ": error while the operator pushes";
    if (std::string(c) == "aftc") {
      EXPECT_DOUBLE_EQ(m["late_from_s"].num(), 30.0);  // 5 s after the release at 25 s
      EXPECT_LE(m["rms_error_late_rad"].num(), 0.03);
    }
  }
}

TEST(Case3, BoundedThroughBothContactsAndAftcBeatsFtc) {
  const Json a = simulate("case3_environment_contact.pbtxt", "aftc", "case3-aftc");
  const Json f = simulate("case3_environment_contact.pbtxt", "ftc", "case3-ftc");
  EXPECT_TRUE(a["bounded"].b);
  EXPECT_TRUE(f["bounded"].b);
  // Passive contact, 2 s to 8 s: 0.4107 rad, at t = 2 s (the tail of the start from
  // q_m - q_s = pi/6; seeds 1..10: 0.41 .. 0.7548); bound 0.8 (1.9x). Its last 4 s, the
  // contact held: 0.2354 (0.199 .. 0.2793); bound 0.4 (1.7x). Non-passive contact, 40 s to 48 s:
  // 0.0030 (0.0026 .. 0.0034); bound 0.006 (2x).
  const double passive = max_error_between("case3-aftc", 2.0, 8.0);
  const double held = max_error_between("case3-aftc", 4.0, 8.0);
  const double non_passive = max_error_between("case3-aftc", 40.0, 48.0);
  std::printf(
      "case 3 aftc: max |e| in the passive contact %.4f rad (bound 0.8), its last 4 s "
      "%.4f (0.4), in the non-passive contact %.4f (0.006)\n",
      passive, held, non_passive);
  EXPECT_LT(passive, 0.8);
  EXPECT_LT(held, 0.4);
  EXPECT_LT(non_passive, 0.006);
  EXPECT_LT(a["rms_error_late_rad"].num(), f["rms_error_late_rad"].num());
}

TEST(Experiment3Dof, SlaveFollowsTheOperatedMaster) {
  const Json a = simulate("experiment_3dof.pbtxt", "aftc", "exp3-aftc");
  EXPECT_TRUE(a["bounded"].b);
  // With the master device's gravity compensation and the slave's gravity_ff (docs/results.md):
  // late RMS 0.0492 rad (seeds 1, 3, 5, 7, 9: 0.0487 .. 0.0518), max 0.0805 (0.0751 .. 0.0874).
  // Without them: RMS 0.0837, max 0.1172 (the master hangs; the slave's weight held through e);
  // with the master's compensation only: RMS 0.158. Bounds 0.07 (1.35x the worst seed) and 0.12.
  std::printf("3-DOF aftc: rms_error_late %.4f rad (bound 0.07), max_error_late %.4f rad "
              "(bound 0.12)\n",
              a["rms_error_late_rad"].num(), a["max_error_late_rad"].num());
  EXPECT_LT(a["rms_error_late_rad"].num(), 0.07);
  EXPECT_LT(a["max_error_late_rad"].num(), 0.12);
  // The hand moves the master: from 10 s on, joint 1's mean is -0.26 rad (seeds: -0.29 .. -0.24)
  // under a reference around +0.34; it hung at -1.20 without the compensation, at -0.97 with the
  // master's only. Bound -0.6.
  double sum = 0.0;
  int n = 0;
  for (const std::vector<double>& row : csv_columns("exp3-aftc", "q_m_1")) {
    if (row[0] < 10.0) continue;
    sum += row[1];
    ++n;
  }
  ASSERT_GT(n, 0);
  std::printf("3-DOF aftc: late mean q_m_1 %.3f rad (bound > -0.6)\n", sum / n);
  EXPECT_GT(sum / n, -0.6);
}

TEST(Determinism, SameScenarioAndSeedGiveIdenticalBytes) {
  simulate("case1_free_motion.pbtxt", "aftc", "det-a", "--seed 5");
  simulate("case1_free_motion.pbtxt", "aftc", "det-b", "--seed 5");
  simulate("case1_free_motion.pbtxt", "aftc", "det-c", "--seed 6");
  for (const char* f : {"trajectory.csv", "metrics.json", "recording.mcap"}) {
    EXPECT_EQ(slurp(kOut / "det-a" / f), slurp(kOut / "det-b" / f)) << f;
  }
  EXPECT_NE(slurp(kOut / "det-a" / "trajectory.csv"), slurp(kOut / "det-c" / "trajectory.csv"));
}

TEST(TrajectoryCsv, HeaderAndRowSpacing) {
  simulate("case1_free_motion.pbtxt", "aftc", "csv");
  std::ifstream in(kOut / "csv" / "trajectory.csv");
  std::string header, r0, r1;
  std::getline(in, header);
  std::getline(in, r0);
  std::getline(in, r1);
  // The columns of the field table (docs/metrics.md#glossary), in its order.
  EXPECT_EQ(header,
            "t,q_m_1,q_m_2,q_s_1,q_s_2,dq_m_1,dq_m_2,dq_s_1,dq_s_2,ddq_m_1,ddq_m_2,ddq_s_1,ddq_s_2,"
            "e_m_1,e_m_2,e_s_1,e_s_2,de_m_1,de_m_2,de_s_1,de_s_2,S_m_1,S_m_2,S_s_1,S_s_2,"
            "tau_m_1,tau_m_2,tau_s_1,tau_s_2,tau_ext_m_1,tau_ext_m_2,tau_ext_s_1,tau_ext_s_2,"
            "wave_m_1,wave_m_2,wave_s_1,wave_s_2,wave_in_m_1,wave_in_m_2,wave_in_s_1,wave_in_s_2,"
            "energy_m_1,energy_m_2,energy_s_1,energy_s_2,energy_obs_m_1,energy_obs_m_2,"
            "energy_obs_s_1,energy_obs_s_2,energy_diss_m_1,energy_diss_m_2,energy_diss_s_1,"
            "energy_diss_s_2,"
            "age_bwd,age_fwd,delay_bwd,delay_fwd,delay_est_bwd,delay_est_fwd,mode_m,mode_s,"
            "limits_m,limits_s,w_norm_m,w_norm_s,lateness_m,lateness_s,offset_est_m,offset_est_s,"
            "remote_seq_m,remote_seq_s");
  EXPECT_EQ(r0.substr(0, 9), "0.000000,");
  EXPECT_EQ(r1.substr(0, 9), "0.010000,");
  int rows = 2;
  std::string line;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 3000);
}

TEST(BadInput, ConfigProblemsExitTwoWithOneLineEach) {
  const fs::path bad = kOut / "bad.pbtxt";
  fs::create_directories(kOut);
  std::string text = slurp(kScenarios + "case1_free_motion.pbtxt");
  text.replace(text.find("dof: 2"), 6, "dof: 2\nmetrics { late_from_s: -1 }");
  text.replace(text.find("metrics { late_from_s: 10 settle_tol_rad: 0.02 }"), 48, "");
  text.replace(text.find("q0_rad: [0, 0]"), 14, "q0_rad: [0]");
  std::ofstream(bad) << text;
  CommandResult r = run_shell(std::string(TELEOP_SIM_BIN) + " --scenario " + bad.string() +
                              " --out " + (kOut / "bad").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("slave.q0_rad: has 1 values, expected 2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("metrics.late_from_s = -1"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(kOut / "bad" / "metrics.json"));

  r = run_shell(std::string(TELEOP_SIM_BIN) + " --scenario /nonexistent.pbtxt");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("/nonexistent.pbtxt: cannot open the scenario file (No such file or "
                          "directory)"),
            std::string::npos)
      << r.output;

  // A typo gets the nearest field; a range error names the field as the file writes it.
  const auto rejected_saying = [&](const std::string& scenario, const std::string& want) {
    std::ofstream(bad) << scenario;
    const CommandResult c = run_shell(std::string(TELEOP_SIM_BIN) + " --scenario " + bad.string());
    EXPECT_EQ(c.exit_code, 2) << c.output;
    EXPECT_NE(c.output.find(want), std::string::npos) << want << "\n" << c.output;
  };
  text = slurp(kScenarios + "case1_free_motion.pbtxt");
  text.replace(text.find("channel: PAPER"), 14, "channel: PACKET");
  const std::string paper = "paper_jitter { base_s: 0.4 amplitude_s: 0.3 omega_rad_s: 2 }";
  text.replace(text.find(paper), paper.size(), "paper_jiter { }");
  rejected_saying(text, "has no field named \"paper_jiter\"; did you mean \"paper_jitter\"?");
  text.replace(text.find("paper_jiter { }"), 15, "uniform { lo_s: 0.3 hi_s: 0.1 }");
  rejected_saying(text, "network.forward.uniform.hi_s = 0.1: must be >= uniform.lo_s = 0.3");

  r = run_shell(std::string(TELEOP_SIM_BIN) + " --scenario x --controller pid");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = run_shell(std::string(TELEOP_SIM_BIN) + " --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--scenario"), std::string::npos);
}

// A 10 s run with late_from_s 10 has an empty late window: n/a with a warning in teleop-sim's
// and teleop-report's output, null in both metrics.json, and still bounded (exit 0).
TEST(Metrics, AnEmptyLateWindowIsNullAndNaNotZero) {
  const fs::path dir = kOut / "empty-late";
  fs::remove_all(dir);
  const CommandResult r = run_shell(std::string(TELEOP_SIM_BIN) + " --scenario " + kScenarios +
                                    "case1_free_motion.pbtxt --duration 10 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("rms_error_late n/a (t >= 10 s), max_error_late n/a,"), std::string::npos)
      << r.output;
  const std::string warning = "warning: no step at t >= 10 s (late_from_s) in this 10 s run";
  EXPECT_NE(r.output.find("teleop-sim: " + warning), std::string::npos) << r.output;
  const CommandResult rep = run_shell(std::string(TELEOP_REPORT_BIN) + " " + dir.string() +
                                      " --out " + (dir / "report").string());
  ASSERT_EQ(rep.exit_code, 0) << rep.output;
  EXPECT_NE(rep.output.find("teleop-report: warning: " + dir.string() + ": " +
                            warning.substr(std::string("warning: ").size())),
            std::string::npos)
      << rep.output;
  for (const fs::path& m : {dir / "metrics.json", dir / "report" / "aftc" / "metrics.json"}) {
    const Json j = teleop::json::read_json_file(m.string());
    EXPECT_EQ(j["rms_error_late_rad"].type, Json::Type::kNull) << m;
    EXPECT_EQ(j["max_error_late_rad"].type, Json::Type::kNull) << m;
    EXPECT_TRUE(j["bounded"].b) << m;
    EXPECT_GT(j["delay_fwd_ms"]["p50"].num(), 0.0) << m << ": both directions have data here";
  }
}

// The table says what its lines are and which total to use, before the lines themselves.
TEST(Bounds, TheTableSaysWhatItIsAndWhichTotalToUse) {
  const CommandResult r = run_shell(std::string(TELEOP_BOUNDS_BIN) + " --scenario " + kScenarios +
                                    "case1_free_motion.pbtxt");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("Settling-time upper bounds of the AFTC for case1_free_motion", 0), 0u)
      << r.output;
  EXPECT_NE(r.output.find("Use T literal48+corrected52 = 69.2577 s"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("T = max_i(T1i + T2i), literal48+corrected52      69.2577 s   <- use "
                          "this\n"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("<- use"), r.output.rfind("<- use")) << "one line marked";
}

TEST(Bounds, JsonHasTheSpecValuesForTheDefaults) {
  const CommandResult r = run_shell(std::string(TELEOP_BOUNDS_BIN) + " --scenario " + kScenarios +
                                    "case1_free_motion.pbtxt --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json j = teleop::json::parse_json(r.output);
  EXPECT_NEAR(j["T1_literal_s"].num(), 4.359563, 1e-6);
  EXPECT_NEAR(j["T1_consistent_s"].num(), 6.836430, 1e-6);
  EXPECT_NEAR(j["T2_literal_s"].num(), 8.939601, 1e-6);
  EXPECT_NEAR(j["T2_corrected_s"].num(), 64.898156, 1e-6);
  EXPECT_NEAR(j["T2_rederived_s"].num(), 12.730229, 1e-6);
  EXPECT_NEAR(j["T_total_s"]["literal48+corrected52"].num(), 69.26, 0.005);
  EXPECT_NEAR(j["T_total_s"]["literal48+rederived52"].num(), 17.09, 0.005);
  EXPECT_NEAR(j["T_exact_s"]["0.01"].num(), 1.316245, 1e-6);
  EXPECT_NEAR(j["T_exact_s"]["pi/6"].num(), 5.558392, 1e-6);
  EXPECT_NEAR(j["T_exact_s"]["1"].num(), 6.539588, 1e-6);
  EXPECT_NEAR(j["T_exact_s"]["3"].num(), 7.895158, 1e-6);
  EXPECT_NEAR(j["T_exact_s"]["inf"].num(), 9.375355, 1e-6);
}

TEST(Report, FiguresMetricsAndMarkdownFromTwoRuns) {
  simulate("case1_free_motion.pbtxt", "aftc", "rep-aftc");
  simulate("case1_free_motion.pbtxt", "ftc", "rep-ftc");
  const fs::path out = kOut / "report";
  fs::remove_all(out);
  const CommandResult r =
      run_shell(std::string(TELEOP_REPORT_BIN) + " " + (kOut / "rep-aftc").string() + " " +
                (kOut / "rep-ftc").string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* png : {"position_errors.png", "velocity_errors.png", "velocities.png",
                          "torques.png", "tracking.png", "delays.png"}) {
    const std::string bytes = slurp(out / png);
    ASSERT_GT(bytes.size(), 10000u) << png;
    EXPECT_EQ(bytes.substr(1, 3), "PNG") << png;
  }
  // The report recomputes the metrics from the recording with the simulator's code: same bytes.
  EXPECT_EQ(slurp(out / "aftc" / "metrics.json"), slurp(kOut / "rep-aftc" / "metrics.json"));
  EXPECT_EQ(slurp(out / "ftc" / "trajectory.csv"), slurp(kOut / "rep-ftc" / "trajectory.csv"));
  const std::string md = slurp(out / "report.md");
  EXPECT_NE(md.find("rms_error_late_rad"), std::string::npos);
  EXPECT_NE(md.find("tracking.png"), std::string::npos);

  const CommandResult bad =
      run_shell(std::string(TELEOP_REPORT_BIN) + " /nonexistent --out " + out.string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("/nonexistent: no recording.mcap"), std::string::npos) << bad.output;
}

}  // namespace

namespace {

TEST(Signals, SigtermStopsCleanlyWithCompleteOutputs) {
  // A 3000 s scenario takes several seconds; SIGTERM after 0.4 s must end it with exit 130 and
  // complete files (the recording's footer, metrics.json for the steps run).
  fs::create_directories(kOut);
  std::string text = slurp(kScenarios + "case1_free_motion.pbtxt");
  text.replace(text.find("duration_s: 30"), 14, "duration_s: 3000");
  const fs::path scenario = kOut / "long.pbtxt";
  std::ofstream(scenario) << text;
  const fs::path dir = kOut / "sigterm";
  fs::remove_all(dir);
  const CommandResult r =
      run_shell("timeout --preserve-status -s TERM 0.4 " + std::string(TELEOP_SIM_BIN) +
                " --scenario " + scenario.string() + " --out " + dir.string());
  EXPECT_EQ(r.exit_code, 130) << r.output;
  EXPECT_NE(r.output.find("INTERRUPTED by a signal"), std::string::npos) << r.output;
  const Json m = teleop::json::read_json_file((dir / "metrics.json").string());
  EXPECT_GT(m["duration_s"].num(), 1.0);
  EXPECT_LT(m["duration_s"].num(), 3000.0);
  // teleop-report reads it back as complete (it would warn about a truncated tail).
  const CommandResult rep = run_shell(std::string(TELEOP_REPORT_BIN) + " " + dir.string() +
                                      " --out " + (kOut / "sigterm-report").string());
  EXPECT_EQ(rep.exit_code, 0) << rep.output;
  EXPECT_EQ(rep.output.find("truncated"), std::string::npos) << rep.output;
}

}  // namespace

namespace {

TEST(BadInput, NetworkModelsAreRejectedWithExitTwo) {
  fs::create_directories(kOut);
  const fs::path bad_trace = kOut / "bad_trace.csv";
  std::ofstream(bad_trace) << "t_send_s,delay_s\n0.0,0.1\n0.5,0.2\n1.0,oops\n";
  std::string text = slurp(kScenarios + "case1_free_motion.pbtxt");
  text.replace(text.find("channel: PAPER"), 14, "channel: PACKET");
  text.replace(
      text.find(
          "forward  { paper_jitter { base_s: 0.4 amplitude_s: 0.3 omega_rad_s: 2 } seed: 1 }"),
      83, "forward { constant { delay_s: -0.2 } loss { bernoulli: 1.5 } }");
  text.replace(
      text.find(
          "backward { paper_jitter { base_s: 0.3 amplitude_s: 0.2 omega_rad_s: 3 } seed: 2 }"),
      83, "backward { trace_file: \"" + bad_trace.string() + "\" duplicate_probability: -0.1 }");
  const fs::path scenario = kOut / "bad_network.pbtxt";
  std::ofstream(scenario) << text;
  CommandResult r = run_shell(std::string(TELEOP_SIM_BIN) + " --scenario " + scenario.string() +
                              " --out " + (kOut / "bad_network").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  for (const std::string& want :
       {std::string("network.forward.constant.delay_s = -0.2"),
        std::string("network.forward.loss.bernoulli = 1.5"),
        std::string("network.backward.duplicate_probability = -0.1"),
        bad_trace.string() + ":4: expected t_send_s,delay_s or t_send_s,drop, got '1.0,oops'"}) {
    EXPECT_NE(r.output.find(want), std::string::npos) << want << "\n" << r.output;
  }
  // A missing trace file is named too.
  text.replace(text.find(bad_trace.string()), bad_trace.string().size(), "/nonexistent/trace.csv");
  std::ofstream(scenario) << text;
  r = run_shell(std::string(TELEOP_SIM_BIN) + " --scenario " + scenario.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/trace.csv: cannot open"), std::string::npos) << r.output;
}

// A plant that diverges at once (the slave's true masses 1e-9 kg): teleop-sim says which side
// faulted and when, records the step whose state is no longer finite (bounded false), stops there
// and exits 1; it no longer stops after one step calling the run bounded with exit 0.
TEST(BadInput, ADivergingPlantIsAFaultAndExitsOne) {
  fs::create_directories(kOut);
  std::string text = slurp(kScenarios + "case1_free_motion.pbtxt");
  const std::string plant = "plant   { mass_kg: [1.3, 1.2]";
  ASSERT_NE(text.find(plant), std::string::npos);
  text.replace(text.find(plant), plant.size(), "plant   { mass_kg: [1e-9, 1e-9]");
  const fs::path scenario = kOut / "diverging.pbtxt";
  std::ofstream(scenario) << text;
  const fs::path dir = kOut / "diverging";
  fs::remove_all(dir);
  const CommandResult r = run_shell(std::string(TELEOP_SIM_BIN) + " --scenario " +
                                    scenario.string() + " --out " + dir.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("teleop-sim: the slave faulted at t = 0.00"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("its own state was not finite or absurd; the run diverged and stopped"),
            std::string::npos)
      << r.output;
  const Json m = teleop::json::read_json_file((dir / "metrics.json").string());
  EXPECT_FALSE(m["bounded"].b);
  const teleop::recording::Contents c = teleop::recording::read((dir / "recording.mcap").string());
  ASSERT_GE(c.steps.size(), 2u);
  EXPECT_EQ(c.steps.back().of(teleop::Side::kSlave).mode, 1.0) << "the fault hold";
  EXPECT_FALSE(std::isfinite(c.steps.back().of(teleop::Side::kSlave).q[0]));
}

TEST(BadInput, TraceWithDropRowsUnderThePaperChannelExitsTwo) {
  // The paper's channel reads a delay at the receiver's time: a drop row has none, so the trace
  // is refused. One line names the file and the first drop.
  fs::create_directories(kOut);
  const fs::path trace = kOut / "drops.csv";
  std::ofstream(trace) << "t_send_s,delay_s\n0.0,0.3\n0.5,0.3\n# a burst\n0.6,drop\n0.7,0.3\n";
  std::string text = slurp(kScenarios + "case1_free_motion.pbtxt");
  text.replace(text.find("duration_s: 30"), 14, "duration_s: 3");
  text.replace(
      text.find(
          "forward  { paper_jitter { base_s: 0.4 amplitude_s: 0.3 omega_rad_s: 2 } seed: 1 }"),
      83, "forward { trace_file: \"" + trace.string() + "\" }");
  const fs::path scenario = kOut / "drops_paper.pbtxt";
  std::ofstream(scenario) << text;
  const fs::path dir = kOut / "drops-paper";
  fs::remove_all(dir);
  CommandResult r = run_shell(std::string(TELEOP_SIM_BIN) + " --scenario " + scenario.string() +
                              " --out " + dir.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_NE(r.output.find(scenario.string() + ": network.forward.trace_file = " + trace.string() +
                          ": line 5 is a drop row"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("the paper's channel has no per-packet fate"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("use network.channel: PACKET"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "trajectory.csv"));
  // The same trace over the packet channel runs, with finite delays throughout.
  text.replace(text.find("channel: PAPER"), 14, "channel: PACKET");
  std::ofstream(scenario) << text;
  r = run_shell(std::string(TELEOP_SIM_BIN) + " --scenario " + scenario.string() + " --out " +
                dir.string() + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const teleop::csv::Table csv = teleop::csv::read((dir / "trajectory.csv").string());
  EXPECT_EQ(csv.rows.size(), 300u);
  // The ages at use and the transport delays are NaN ("no sample yet": nothing to plot, no 0 s)
  // only before the first sample arrives, finite after.
  const std::size_t age = csv.column("age_fwd"), transport = csv.column("delay_fwd");
  bool arrived = false;
  for (const std::vector<double>& row : csv.rows) {
    arrived = arrived || !std::isnan(row[transport]);
    EXPECT_EQ(std::isnan(row[age]), !arrived) << "t = " << row[0];
    EXPECT_EQ(std::isnan(row[transport]), !arrived) << "t = " << row[0];
  }
  EXPECT_TRUE(arrived);
}

TEST(PacketChannel, Case1OverThePacketChannelWithLoss) {
  // The same case with each sample's own delay, 5 % loss and reordering, as on the wire.
  fs::create_directories(kOut);
  std::string text = slurp(kScenarios + "case1_free_motion.pbtxt");
  text.replace(text.find("channel: PAPER"), 14, "channel: PACKET");
  text.replace(text.find("seed: 1 }"), 9, "seed: 1 loss { bernoulli: 0.05 } }");
  const fs::path scenario = kOut / "case1_packet.pbtxt";
  std::ofstream(scenario) << text;
  const fs::path dir = kOut / "case1-packet";
  const CommandResult r = run_shell(std::string(TELEOP_SIM_BIN) + " --scenario " +
                                    scenario.string() + " --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json m = teleop::json::read_json_file((dir / "metrics.json").string());
  EXPECT_TRUE(m["bounded"].b);
  EXPECT_LE(m["rms_error_late_rad"].num(), 0.05);
  // The per-packet fates are written and replayable; about 5 % of the forward packets dropped.
  std::ifstream in(dir / "packets_forward.csv");
  std::string line;
  size_t rows = 0, drops = 0;
  std::getline(in, line);
  while (std::getline(in, line)) {
    ++rows;
    if (line.find("drop") != std::string::npos) ++drops;
  }
  EXPECT_EQ(rows, 30000u);
  EXPECT_NEAR(static_cast<double>(drops) / static_cast<double>(rows), 0.05, 0.01);
}

}  // namespace

namespace {

// Largest |value| and largest value of the trajectory.csv columns starting with `prefix`.
std::pair<double, double> column_extremes(const std::string& name, const std::string& prefix) {
  double max_abs = 0.0, max = -INFINITY;
  for (const std::vector<double>& row : csv_columns(name, prefix)) {
    for (std::size_t c = 1; c < row.size(); ++c) {
      max_abs = std::max(max_abs, std::abs(row[c]));
      max = std::max(max, row[c]);
    }
  }
  return {max_abs, max};
}

}  // namespace

TEST(Limits, SlaveTorqueVelocityAndPositionLimitsActAndAreCounted) {
  // Case 1 with tight limits on the slave: the AFTC's first second wants up to ~77 N m (gravity
  // needs up to 48 N m, so a lower torque limit could not brake a fall), the slave's first
  // swing is faster than 0.5 rad/s, and it comes to rest against the lower position bound.
  std::string text = slurp(kScenarios + "case1_free_motion.pbtxt");
  text.replace(text.find("slave {") + 7, 0,
               "\n  limits { torque_nm: [60, 60] velocity_rad_s: [0.5, 0.5]"
               " position_min_rad: [-1, -1] position_max_rad: [0.3, 0.3] }");
  fs::create_directories(kOut);
  const fs::path sc = kOut / "limits.pbtxt";
  std::ofstream(sc) << text;
  const fs::path dir = kOut / "limits";
  fs::remove_all(dir);
  const CommandResult r = run_shell(std::string(TELEOP_SIM_BIN) + " --scenario " + sc.string() +
                                    " --out " + dir.string() + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json m = teleop::json::read_json_file((dir / "metrics.json").string());
  EXPECT_TRUE(m["bounded"].b);
  const double torque = m["limit_steps"]["torque"].num(), vel = m["limit_steps"]["velocity"].num(),
               pos = m["limit_steps"]["position"].num();
  const auto [fs_abs, fs_max] = column_extremes("limits", "tau_s_");
  const auto [dqs_abs, dqs_max] = column_extremes("limits", "dq_s_");
  const auto [qs_abs, qs_max] = column_extremes("limits", "q_s_");
  std::printf(
      "slave limits: torque acted on %.0f steps, velocity %.0f, position %.0f; max |Fs| "
      "%.3f N m (limit 60), max |dqs| %.3f rad/s (0.5), max qs %.3f rad (0.3)\n",
      torque, vel, pos, fs_abs, dqs_abs, qs_max);
  EXPECT_GT(torque, 0);
  EXPECT_GT(vel, 0);
  EXPECT_GT(pos, 0);
  EXPECT_LE(fs_abs, 60.0 + 1e-9);
  // Braking past the bound uses the nominal gravity: the true arm is heavier, so it settles
  // at (g_true - g_nominal) / brake_damping above the bound (about 0.1 rad/s here).
  EXPECT_LT(dqs_abs, 0.5 * 1.5);
  EXPECT_LT(qs_max, 0.3 + 0.1);  // a soft wall: a small penetration
}
