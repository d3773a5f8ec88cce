// teleop-report as a user runs it on a networked run whose master ended early, on Case 3 from
// teleop-sim, and on the five laws on Case 1: the warnings, the survivor's safety figures, the
// event bands, the default title, a label and a colour per run, the laws' own figures. Also where
// the event windows come from: the recording's header (resolved when the run started, so a
// relative trace_file and the cwd do not matter), the scenario text of an older recording, and
// report.md's warning when neither gives them.
// The networked run is made from a teleop-sim recording split into the two sides' halves, so the
// test needs no DDS and no real time.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "command.hpp"
#include "pair_launcher.hpp"
#include "teleop/core/json.hpp"
#include "teleop/recording/recording.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::testing::run_shell;
using teleop::testing::slurp;

const fs::path kOut = fs::path(TELEOP_BINARY_DIR) / "test-out" / "report_cli";

// Case 3 for 6 s from teleop-sim, into kOut/name.
fs::path case3(const std::string& name) {
  const fs::path dir = kOut / name;
  fs::remove_all(dir);
  const auto r = run_shell(std::string(TELEOP_SIM_BIN) +
                           " --scenario " TELEOP_SOURCE_DIR
                           "/deploy/scenarios/case3_environment_contact.pbtxt --duration 6 --out " +
                           dir.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return dir;
}

TEST(ReportCli, ASideThatEndedEarlyIsNamedAndTheSurvivorsHoldIsReported) {
  const teleop::recording::Contents sim =
      teleop::recording::read((case3("sim") / "recording.mcap").string());
  ASSERT_EQ(sim.steps.size(), 6000u);
  // The master stopped at 3 s; the slave ran on and held from then (its watchdog). One master
  // step in ten started 2 ms late: 300 misses in the 9000 steps of both sides.
  const fs::path run_dir = kOut / "interrupted";
  fs::remove_all(run_dir);
  for (const bool master : {true, false}) {
    const fs::path side = run_dir / (master ? "master" : "slave");
    fs::create_directories(side);
    teleop::recording::Writer w((side / "recording.mcap").string(), sim.header);
    for (std::size_t k = 0; k < sim.steps.size(); ++k) {
      teleop::recording::StepRecord r = sim.steps[k];
      if (master && r.t >= 3.0) break;
      r.of(teleop::Side::kMaster).lateness = master && k % 10 == 0 ? 2e-3 : 0.0;
      if (!master) r.of(teleop::Side::kSlave).mode = r.t >= 3.0 ? 1 : 0;
      w.write(r);
    }
    w.close();
  }
  std::ofstream(run_dir / "master" / "side.json")
      << "{\"side\": \"master\", \"samples_rejected\": 0, \"stopped\": {\"signal\": \"SIGINT\"}}\n";
  std::ofstream(run_dir / "slave" / "side.json")
      << "{\"side\": \"slave\", \"samples_rejected\": 0}\n";
  std::ofstream(kOut / "floor.json") << "{\"floor_miss_ratio\": 0.004}\n";

  const fs::path out = kOut / "interrupted-report";
  fs::remove_all(out);
  const auto r = run_shell("env TELEOP_RT_FLOOR=" + (kOut / "floor.json").string() +
                           " " TELEOP_REPORT_BIN " " + run_dir.string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: " + run_dir.string() +
                          ": the master ended early, at t = 3.00 s, 3.00 s before the slave's end "
                          "(stopped by SIGINT); the slave's figures cover its whole run (safe "
                          "hold 3.00 s in 1 entry)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("deadline misses 3.33 % of the steps, 8.3 x this machine's floor of "
                          "0.40 % (" +
                          (kOut / "floor.json").string() + ")"),
            std::string::npos)
      << r.output;
  const teleop::json::Json m =
      teleop::json::read_json_file((out / "aftc-networked" / "metrics.json").string());
  EXPECT_NEAR(m["safe_hold_s"]["slave"].num(), 3.0, 1e-9);
  EXPECT_TRUE(fs::exists(out / "safety.png"));
  const std::string gp = slurp(out / "plots.gp");
  EXPECT_NE(gp.find("title 'hold, slave'"), std::string::npos);
  EXPECT_NE(gp.find("from first 3, graph 0 to first 5.99, graph 0.06 front"), std::string::npos)
      << "the hold strip to the end of the slave's run (the x range's end)";
  const std::string md = slurp(out / "report.md");
  EXPECT_NE(md.find("# case3_environment_contact, aftc networked\n"), std::string::npos) << md;
  EXPECT_NE(md.find("## Warnings"), std::string::npos);
  EXPECT_NE(md.find("| `" + run_dir.string() + "` |"), std::string::npos) << "the input folder";
  EXPECT_EQ(md.find("{\"p50\""), std::string::npos) << md;
}

TEST(ReportCli, Case3ContactsAreBandsAndTheTitleNamesTheScenario) {
  const fs::path dir = case3("case3");
  const fs::path out = kOut / "case3-report";
  fs::remove_all(out);
  const auto r =
      run_shell(std::string(TELEOP_REPORT_BIN) + " " + dir.string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string gp = slurp(out / "plots.gp");
  // The passive contact of 2-8 s, clipped to the 6 s run; the non-passive one (40-48 s) is not
  // in it.
  EXPECT_NE(gp.find("set object rect from first 2, graph 0 to first 5.99, graph 1 behind"),
            std::string::npos)
      << gp.substr(0, 3000);
  EXPECT_NE(gp.find("title 'contact (passive)'"), std::string::npos);
  EXPECT_NE(gp.find("title \"case3_environment_contact, aftc\\nPosition tracking"),
            std::string::npos)
      << "the default title, and the caption on its own line when both do not fit";
  EXPECT_NE(slurp(out / "report.md").find("# case3_environment_contact, aftc\n"),
            std::string::npos);
}

// The rows of report.md's "Event windows" table.
std::string event_rows(const std::string& md) {
  const std::size_t begin = md.find("## Event windows");
  const std::size_t end = md.find("## Figures", begin);
  return begin == std::string::npos ? "" : md.substr(begin, end - begin);
}

// Case 3 given `--network links/net.pbtxt`, whose trace_file is relative ("flat.csv", beside it),
// run and reported from different directories: the contact windows are in report.md and on the
// figures, and nothing says they are not marked. The header of the recording carries them.
TEST(ReportCli, ARunWithARelativeTraceIsReportedFromAnywhereWithItsWindows) {
  const fs::path d = kOut / "relative-trace";
  fs::remove_all(d);
  fs::create_directories(d / "links");
  {
    std::ofstream trace(d / "links" / "flat.csv");
    trace << "t_send_s,delay_s\n";
    for (int k = 0; k <= 10; ++k) trace << k << ",0.1\n";
  }
  std::ofstream(d / "links" / "net.pbtxt")
      << "network {\n  channel: PACKET\n  forward { trace_file: \"flat.csv\" }\n"
         "  backward { trace_file: \"flat.csv\" }\n}\n";
  auto r = run_shell("cd " + d.string() + " && " + TELEOP_SIM_BIN +
                     " --scenario " TELEOP_SOURCE_DIR
                     "/deploy/scenarios/case3_environment_contact.pbtxt --duration 6 "
                     "--network links/net.pbtxt --out run -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const teleop::recording::Contents c =
      teleop::recording::read((d / "run" / "recording.mcap").string());
  EXPECT_TRUE(c.header.has_scenario_summary);
  EXPECT_EQ(c.header.scenario_name, "case3_environment_contact");
  ASSERT_EQ(c.header.scenario_windows.size(), 2u);
  EXPECT_EQ(c.header.scenario_windows[0].kind, "contact (passive)");

  r = run_shell("cd / && " TELEOP_REPORT_BIN " " + (d / "run").string() + " --out " +
                (d / "report").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("not marked"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("does not load"), std::string::npos) << r.output;
  const std::string md = slurp(d / "report" / "report.md");
  EXPECT_EQ(md.find("not marked"), std::string::npos) << md;
  EXPECT_NE(md.find("# case3_environment_contact, aftc\n"), std::string::npos) << md;
  const std::string rows = event_rows(md);
  EXPECT_NE(rows.find("| aftc | contact (passive) | 2 | 8 |"), std::string::npos) << md;
  EXPECT_NE(rows.find("| aftc | contact (non-passive) (outside the run) | 40 | 48 |"),
            std::string::npos)
      << md;
  EXPECT_NE(slurp(d / "report" / "plots.gp")
                .find("set object rect from first 2, graph 0 to first 5.99, graph 1 behind"),
            std::string::npos);
}

// A copy of `from`'s recording into `to` with the header `edit` made of it: recording.mcap, or
// with W = LegacyWriter the older recording.pb (teleop-report reads either).
template <class W = teleop::recording::Writer, class Edit>
void rewrite(const fs::path& from, const fs::path& to, Edit edit) {
  const teleop::recording::Contents c = teleop::recording::read((from / "recording.mcap").string());
  teleop::recording::HeaderInfo h = c.header;
  edit(h);
  fs::remove_all(to);
  fs::create_directories(to);
  constexpr bool legacy = std::is_same_v<W, teleop::recording::LegacyWriter>;
  W w((to / (legacy ? "recording.pb" : "recording.mcap")).string(), h);
  for (const teleop::recording::StepRecord& s : c.steps) w.write(s);
}

// Recordings made before the header carried the windows: the windows from the scenario text,
// its trace files not opened (a relative one named a file of another directory); the fixture
// of format 1 too. A text that does not load: report.md says the windows are not marked.
TEST(ReportCli, OlderRecordingsTakeTheirWindowsFromTheScenarioTextOrSaySoInReportMd) {
  const fs::path sim = case3("older-source");
  // A run directory of before MCAP: recording.pb (format 2), read by teleop-report as before.
  rewrite<teleop::recording::LegacyWriter>(
      sim, kOut / "older", [](teleop::recording::HeaderInfo& h) {
        h.has_scenario_summary = false;
        h.scenario_windows.clear();
        // As make demo's replay had it: a trace relative to a directory that is not the scenario's.
        const std::size_t forward =
            h.scenario_text.find("forward {", h.scenario_text.find("\nnetwork {"));
        ASSERT_NE(forward, std::string::npos) << h.scenario_text;
        h.scenario_text.insert(forward + 9, "\n    trace_file: \"run/slave/packets_in.csv\"");
      });
  const fs::path out = kOut / "older-report";
  fs::remove_all(out);
  auto r = run_shell("cd / && " TELEOP_REPORT_BIN " " + (kOut / "older").string() + " --out " +
                     out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("not marked"), std::string::npos) << r.output;
  std::string md = slurp(out / "report.md");
  EXPECT_NE(event_rows(md).find("| aftc | contact (passive) | 2 | 8 |"), std::string::npos) << md;
  EXPECT_NE(md.find("# case3_environment_contact, aftc\n"), std::string::npos) << md;

  r = run_shell(TELEOP_REPORT_BIN " " TELEOP_SOURCE_DIR "/tests/data/format1 --out " +
                (kOut / "format1-report").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  md = slurp(kOut / "format1-report" / "report.md");
  EXPECT_NE(event_rows(md).find("| aftc | contact (passive) (outside the run) | 2 | 8 |"),
            std::string::npos)
      << md;

  rewrite(sim, kOut / "lost", [](teleop::recording::HeaderInfo& h) {
    h.has_scenario_summary = false;
    h.scenario_windows.clear();
    h.scenario_text = "dof: 2\nno_such_field: 1\n";
  });
  fs::remove_all(kOut / "lost-report");
  r = run_shell(TELEOP_REPORT_BIN " " + (kOut / "lost").string() + " --out " +
                (kOut / "lost-report").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  md = slurp(kOut / "lost-report" / "report.md");
  const std::size_t warning = md.find("## Warnings");
  ASSERT_NE(warning, std::string::npos) << md;
  EXPECT_NE(md.find("- **aftc**: the scenario's event windows (operator, contacts, outages) are "
                    "not marked: the recording (made before recordings carried them) holds a "
                    "scenario text that does not load ("),
            std::string::npos)
      << md;
  EXPECT_NE(r.output.find("are not marked"), std::string::npos) << "and on stderr\n" << r.output;
  EXPECT_NE(event_rows(md).find("| aftc | none | | |"), std::string::npos) << md;
}

// teleop-compare: JSON on stdout as before; with --json FILE the same JSON into FILE and the
// comparison in words on stdout (make demo's last line), its percentage the JSON's ratio.
TEST(ReportCli, TeleopCompareSaysItInWordsAndKeepsItsJson) {
  const fs::path a = case3("compare-aftc");
  const fs::path b = kOut / "compare-ftc";
  fs::remove_all(b);
  auto r = run_shell(std::string(TELEOP_SIM_BIN) +
                     " --scenario " TELEOP_SOURCE_DIR
                     "/deploy/scenarios/case3_environment_contact.pbtxt --duration 6 "
                     "--controller ftc -q --out " +
                     b.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string ab = " " + a.string() + " " + b.string();
  r = run_shell(TELEOP_COMPARE_BIN + ab);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string json_text = r.output;
  EXPECT_EQ(json_text.rfind("{\"rows\": 600, \"from_s\": 0, \"max_diff_rad\": ", 0), 0u)
      << json_text;
  const teleop::json::Json j = teleop::json::JsonParser(json_text).parse();

  const fs::path file = kOut / "compare.json";
  r = run_shell(TELEOP_COMPARE_BIN + ab + " --json " + file.string() +
                " --label 'the aftc run' --label ftc");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(slurp(file), json_text) << "the same JSON, in the file";
  char pct[32];
  std::snprintf(pct, sizeof pct, "%.1f %%", 100.0 * j["rms_diff_over_rms_error"].num());
  EXPECT_EQ(r.output.rfind(std::string("ftc differs from the aftc run by ") + pct +
                               " of the RMS error (RMS difference ",
                           0),
            0u)
      << r.output;
  EXPECT_NE(r.output.find("; 600 rows from t = 0 s)\n"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line";

  // Without --label: the folders' names.
  r = run_shell(TELEOP_COMPARE_BIN + ab + " --json " + file.string() + " --from 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("compare-ftc differs from compare-aftc by ", 0), 0u) << r.output;
  EXPECT_NE(r.output.find("rows from t = 2 s)"), std::string::npos) << r.output;
}

// Case 1 for 5 s under `law` from teleop-sim, into kOut/laws/law.
fs::path case1(const std::string& law) {
  const fs::path dir = kOut / "laws" / law;
  fs::remove_all(dir);
  const auto r = run_shell(std::string(TELEOP_SIM_BIN) +
                           " --scenario " TELEOP_SOURCE_DIR
                           "/deploy/scenarios/case1_free_motion.pbtxt --duration 5 --controller " +
                           law + " -q --out " + dir.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return dir;
}

// The runs plots.gp names, in order: (label, colour) from its "# run i: label, colour #rrggbb".
std::vector<std::pair<std::string, std::string>> script_runs(const fs::path& out) {
  std::vector<std::pair<std::string, std::string>> runs;
  std::istringstream gp(slurp(out / "plots.gp"));
  for (std::string line; std::getline(gp, line);) {
    const std::size_t at = line.find("  # run " + std::to_string(runs.size() + 1) + ": ");
    const std::size_t colour = line.rfind(", colour ");
    if (at == std::string::npos || colour == std::string::npos) continue;
    const std::size_t label = line.find(": ", at) + 2;
    runs.emplace_back(line.substr(label, colour - label), line.substr(colour + 9));
  }
  return runs;
}

void expect_runs(const fs::path& out, const std::vector<std::string>& labels) {
  const auto runs = script_runs(out);
  ASSERT_EQ(runs.size(), labels.size());
  std::set<std::string> colours;
  const std::string md = slurp(out / "report.md");
  std::string header = "| metric |";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    EXPECT_EQ(runs[i].first, labels[i]);
    colours.insert(runs[i].second);
    EXPECT_NE(md.find("| " + labels[i] + " | `" + runs[i].second + "` |"), std::string::npos)
        << "the runs table gives " << labels[i] << "'s colour\n"
        << md;
    EXPECT_TRUE(fs::exists(out / labels[i] / "trajectory.csv")) << "a folder per run";
    header += " " + labels[i] + " |";
  }
  EXPECT_EQ(colours.size(), labels.size()) << "a colour per run";
  EXPECT_NE(md.find(header + "\n"), std::string::npos) << "one column per run\n" << md;
}

TEST(ReportCli, FiveLawsOnOneNetworkInOneReportEachWithItsColourAndItsOwnFigure) {
  const std::vector<std::string> laws = {"aftc", "ftc", "pd", "wave", "tdpa"};
  std::string dirs;
  for (const std::string& law : laws) dirs += " " + case1(law).string();
  const fs::path out = kOut / "five-laws";
  fs::remove_all(out);
  auto r = run_shell(std::string(TELEOP_REPORT_BIN) + dirs + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = slurp(out / "report.md");
  EXPECT_NE(md.find("# case1_free_motion, aftc vs ftc vs pd vs wave vs tdpa\n"), std::string::npos)
      << md;
  expect_runs(out, laws);
  EXPECT_TRUE(fs::exists(out / "wave_energy.png"));
  EXPECT_TRUE(fs::exists(out / "tdpa_energy.png"));
  EXPECT_NE(md.find("](wave_energy.png)"), std::string::npos);
  EXPECT_NE(md.find("](tdpa_energy.png)"), std::string::npos);

  // The wave run's channel energy at every step, the curve whose minimum metrics.json gives.
  std::istringstream energy(slurp(out / "wave" / "wave_energy.csv"));
  std::string line;
  std::getline(energy, line);
  EXPECT_EQ(line, "t,E_wave");
  std::size_t steps = 0;
  double min_e = 0.0;  // the store starts empty
  while (std::getline(energy, line)) {
    ++steps;
    min_e = std::min(min_e, std::stod(line.substr(line.find(',') + 1)));
  }
  EXPECT_EQ(steps, 5000u) << "every 1 ms step of the 5 s";
  const teleop::json::Json m =
      teleop::json::read_json_file((out / "wave" / "metrics.json").string());
  EXPECT_NEAR(m["wave_energy_min_j"].num(), min_e, 1e-6);
  EXPECT_FALSE(fs::exists(out / "aftc" / "wave_energy.csv")) << "a wave run's file only";

  // The same folder without a wave or a TDPA run: neither figure.
  r = run_shell(std::string(TELEOP_REPORT_BIN) + " " + (kOut / "laws" / "aftc").string() + " " +
                (kOut / "laws" / "ftc").string() + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(out / "wave_energy.png"));
  EXPECT_FALSE(fs::exists(out / "tdpa_energy.png"));
  EXPECT_EQ(slurp(out / "report.md").find("energy.png"), std::string::npos);

  // Seven runs, the AFTC run three times: three labels, three folders, seven colours.
  const fs::path out7 = kOut / "seven-runs";
  fs::remove_all(out7);
  const std::string aftc = " " + (kOut / "laws" / "aftc").string();
  r = run_shell(std::string(TELEOP_REPORT_BIN) + dirs + aftc + aftc + " --out " + out7.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_runs(out7, {"aftc", "ftc", "pd", "wave", "tdpa", "aftc-2", "aftc-3"});
}

}  // namespace
