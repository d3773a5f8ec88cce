// `--network FILE` (teleop-sim, teleop-master, teleop-slave): FILE's `network { ... }` block
// replaces the scenario's before validation. It applies (delays, and the same bytes as the
// scenario with the block written in), its relative trace paths resolve against FILE's directory,
// a bad file exits 2 naming the file and the field, and the session digest covers it: two sides
// given the same override match, different overrides refuse each other. A pair given one with a
// relative trace is reported from another directory with its scenario's windows.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "command.hpp"
#include "pair_launcher.hpp"
#include "teleop/core/json.hpp"
#include "teleop/recording/recording.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::json::Json;
using teleop::testing::CommandResult;
using teleop::testing::kCase1;
using teleop::testing::PairResult;
using teleop::testing::run_shell;
using teleop::testing::side_args;
using teleop::testing::slurp;
using teleop::testing::system_domain;

const std::string kSim = TELEOP_SIM_BIN;

fs::path write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

fs::path fresh(const std::string& name) {
  return teleop::testing::fresh_dir("network_override", name);
}

Json metrics(const fs::path& dir) {
  return teleop::json::read_json_file((dir / "metrics.json").string());
}

// Case 1's text with its network block (from "network {" at a line start to the next "}" line)
// replaced by `block`.
std::string case1_with_network(const std::string& block) {
  const std::string text = slurp(kCase1);
  const std::size_t begin = text.find("\nnetwork {");
  const std::size_t end = text.find("\n}", begin);
  EXPECT_NE(begin, std::string::npos);
  EXPECT_NE(end, std::string::npos);
  return text.substr(0, begin + 1) + block + text.substr(end + 3);
}

const std::string kConstant =
    "network {\n"
    "  forward { constant { delay_s: 0.1 } }\n"
    "  backward { constant { delay_s: 0.05 } }\n"
    "}\n";

TEST(NetworkOverride, ReplacesTheScenariosBlockInTeleopSim) {
  const fs::path d = fresh("sim");
  const fs::path net = write(d / "constant.pbtxt", "# constant delays\n" + kConstant);
  const fs::path inlined = write(d / "inlined.pbtxt", case1_with_network(kConstant));
  CommandResult r = run_shell(kSim + " --scenario " + kCase1 + " --network " + net.string() +
                              " --out " + (d / "override").string() + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_shell(kSim + " --scenario " + inlined.string() + " --out " + (d / "inlined").string() +
                " -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_shell(kSim + " --scenario " + kCase1 + " --out " + (d / "plain").string() + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;

  // The override's delays, exactly.
  const Json m = metrics(d / "override");
  for (const char* q : {"p50", "p99", "max"}) {
    EXPECT_DOUBLE_EQ(m["delay_fwd_ms"][q].num(), 100.0) << q;
    EXPECT_DOUBLE_EQ(m["delay_bwd_ms"][q].num(), 50.0) << q;
  }
  // The same run as the scenario with the block written in: every byte of the trajectory and the
  // metrics, and the same canonical scenario text in the recordings (the session digest hashes
  // that text: it carries the override).
  for (const char* f : {"trajectory.csv", "metrics.json"}) {
    EXPECT_TRUE(slurp(d / "override" / f) == slurp(d / "inlined" / f)) << f << " differs";
  }
  const std::string text =
      teleop::recording::read((d / "override" / "recording.mcap").string()).header.scenario_text;
  EXPECT_EQ(
      text,
      teleop::recording::read((d / "inlined" / "recording.mcap").string()).header.scenario_text);
  EXPECT_NE(text.find("constant {\n      delay_s: 0.05\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("paper_jitter"), std::string::npos) << text;
  // And not the paper's jitter of the file itself.
  EXPECT_FALSE(slurp(d / "override" / "trajectory.csv") == slurp(d / "plain" / "trajectory.csv"));
  EXPECT_GT(metrics(d / "plain")["delay_fwd_ms"]["p50"].num(), 300.0);
}

TEST(NetworkOverride, TraceFileIsRelativeToTheOverridesDirectory) {
  const fs::path d = fresh("trace");
  std::string trace = "t_send_s,delay_s\n";
  for (int k = 0; k <= 40; ++k) trace += std::to_string(k) + ",0.2\n";
  write(d / "links" / "flat.csv", trace);
  const fs::path net = write(d / "links" / "net.pbtxt",
                             "network {\n  forward { trace_file: \"flat.csv\" }\n"
                             "  backward { trace_file: \"flat.csv\" }\n}\n");
  // Run from another directory: the path resolves against the override file, not the cwd or the
  // scenario's directory.
  const CommandResult r = run_shell("cd / && " + kSim + " --scenario " + kCase1 + " --network " +
                                    net.string() + " --out " + (d / "run").string() + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_DOUBLE_EQ(metrics(d / "run")["delay_fwd_ms"]["p50"].num(), 200.0);
  EXPECT_DOUBLE_EQ(metrics(d / "run")["delay_bwd_ms"]["max"].num(), 200.0);
}

TEST(NetworkOverride, BadFileExits2NamingTheFileAndTheField) {
  const fs::path d = fresh("bad");
  const fs::path bad = write(d / "bad.pbtxt",
                             "network {\n  forward { constant { delay_s: -0.1 } }\n"
                             "  backward { uniform { lo_s: 0.3 hi_s: 0.1 } }\n}\n");
  CommandResult r = run_shell(kSim + " --scenario " + kCase1 + " --network " + bad.string() +
                              " --out " + (d / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(bad.string() + ": network.forward.constant.delay_s = -0.1: "),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(bad.string() + ": network.backward.uniform.hi_s = 0.1: "),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(d / "out" / "metrics.json"));

  // A bad scenario and a bad override: every problem at once, each line naming its own file.
  const fs::path scen = write(d / "scenario.pbtxt", case1_with_network("network { }\n"));
  std::string text = slurp(scen);
  text.replace(text.find("q0_rad: [0, 0]"), 14, "q0_rad: [0]");
  write(scen, text);
  r = run_shell(kSim + " --scenario " + scen.string() + " --network " + bad.string() + " --out " +
                (d / "out").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(scen.string() + ": slave.q0_rad: has 1 values"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(bad.string() + ": network.forward.constant.delay_s"), std::string::npos)
      << r.output;

  // Anything but one network block is refused, naming the file.
  const fs::path extra = write(d / "extra.pbtxt", "name: \"x\"\n" + kConstant);
  r = run_shell(kSim + " --scenario " + kCase1 + " --network " + extra.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(extra.string() + ": name: only a network { ... } block"),
            std::string::npos)
      << r.output;
  const fs::path bare = write(d / "bare.pbtxt", "forward { constant { delay_s: 0.1 } }\n");
  r = run_shell(kSim + " --scenario " + kCase1 + " --network " + bare.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(bare.string() + ": line 1:"), std::string::npos) << r.output;
  r = run_shell(kSim + " --scenario " + kCase1 + " --network " + (d / "missing.pbtxt").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find((d / "missing.pbtxt").string() + ": cannot open"), std::string::npos)
      << r.output;

  // The sides check it before any networking.
  for (const char* bin : {TELEOP_MASTER_BIN, TELEOP_SLAVE_BIN}) {
    r = run_shell(std::string(bin) + " --scenario " + kCase1 + " --network " + bad.string() +
                  " --domain " + std::to_string(system_domain(3)) + " --out " +
                  (d / "side").string());
    EXPECT_EQ(r.exit_code, 2) << bin << "\n" << r.output;
    EXPECT_NE(r.output.find(bad.string() + ": network.forward.constant.delay_s = -0.1: "),
              std::string::npos)
        << bin << "\n"
        << r.output;
  }
}

// Both sides on loopback for 2 s; each side's extra arguments.
PairResult run_pair(const std::string& name, int dom, const std::string& master_args,
                    const std::string& slave_args) {
  const fs::path d = fresh("pair-" + name);
  const std::string common = "--quiet --wait-timeout 30 --duration 2 ";
  return teleop::testing::run_pair(
      side_args(TELEOP_SLAVE_BIN, kCase1, dom, d / "slave", common + slave_args),
      side_args(TELEOP_MASTER_BIN, kCase1, dom, d / "master", common + master_args), d);
}

TEST(NetworkOverride, SessionDigestCoversTheOverride) {
  const fs::path d = fresh("nets");
  const fs::path a = write(d / "a.pbtxt", kConstant);
  const fs::path a_copy =
      write(d / "copy" / "a.pbtxt", "# the same block, another file\n" + kConstant);
  const fs::path b = write(d / "b.pbtxt",
                           "network {\n  forward { constant { delay_s: 0.1 } }\n"
                           "  backward { constant { delay_s: 0.06 } }\n}\n");
  // The same block (two files, two comments): they match and run.
  PairResult r =
      run_pair("same", system_domain(0), "--network " + a.string(), "--network " + a_copy.string());
  EXPECT_TRUE(r.ok()) << r.output();
  // Different blocks: both refuse (exit 2) and say why.
  r = run_pair("different", system_domain(1), "--network " + a.string(), "--network " + b.string());
  EXPECT_EQ(r.master, 2) << r.output();
  EXPECT_EQ(r.slave, 2) << r.output();
  EXPECT_NE(r.output().find("refusing the slave"), std::string::npos) << r.output();
  EXPECT_NE(r.output().find("refusing the master"), std::string::npos) << r.output();
  // An override against none: refused too (the scenario's own block is the paper's jitter).
  r = run_pair("one-sided", system_domain(2), "--network " + a.string(), "");
  EXPECT_EQ(r.master, 2) << r.output();
  EXPECT_EQ(r.slave, 2) << r.output();
}

// Case 3 as a pair given `--network` with a relative trace_file, reported from another
// directory: the sides' recordings carry the scenario's windows, so the passive contact (2-8 s)
// is listed in report.md and shaded on the figures, and nothing says the windows are lost.
TEST(NetworkOverride, APairWithARelativeTraceIsReportedWithItsContactWindows) {
  const fs::path d = fresh("pair-case3-trace");
  std::string trace = "t_send_s,delay_s\n";
  for (int k = 0; k <= 10; ++k) trace += std::to_string(k) + ",0.1\n";
  write(d / "links" / "flat.csv", trace);
  const fs::path net = write(d / "links" / "net.pbtxt",
                             "network {\n  forward { trace_file: \"flat.csv\" }\n"
                             "  backward { trace_file: \"flat.csv\" }\n}\n");
  const std::string case3 = TELEOP_SOURCE_DIR "/deploy/scenarios/case3_environment_contact.pbtxt";
  const std::string extra = "--quiet --wait-timeout 30 --duration 4 --network " + net.string();
  const int dom = system_domain(4);
  const PairResult p = teleop::testing::run_pair(
      side_args(TELEOP_SLAVE_BIN, case3, dom, d / "run" / "slave", extra),
      side_args(TELEOP_MASTER_BIN, case3, dom, d / "run" / "master", extra), d);
  ASSERT_TRUE(p.ok()) << p.output();
  for (const char* side : {"master", "slave"}) {
    const teleop::recording::HeaderInfo h =
        teleop::recording::read((d / "run" / side / "recording.mcap").string()).header;
    EXPECT_TRUE(h.has_scenario_summary) << side;
    ASSERT_FALSE(h.scenario_windows.empty()) << side;
    EXPECT_EQ(h.scenario_windows[0].kind, "contact (passive)") << side;
  }
  const CommandResult r = run_shell("cd / && " TELEOP_REPORT_BIN " " + (d / "run").string() +
                                    " --out " + (d / "report").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("not marked"), std::string::npos) << r.output;
  const std::string md = slurp(d / "report" / "report.md");
  EXPECT_EQ(md.find("not marked"), std::string::npos) << md;
  EXPECT_NE(md.find("| aftc-networked | contact (passive) | 2 | 8 |"), std::string::npos) << md;
  EXPECT_NE(
      slurp(d / "report" / "plots.gp").find("set object rect from first 2, graph 0 to first "),
      std::string::npos);
}

}  // namespace
