// teleop-report: recordings -> trajectory.csv, metrics.json, the paper's figures, report.md.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>

#include "teleop/core/json.hpp"
#include "teleop/netem/link.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/report/report.hpp"
#include "teleop/metrics/merge.hpp"
#include "teleop/metrics/metrics.hpp"
#include "teleop/metrics/trajectory_csv.hpp"

namespace fs = std::filesystem;

namespace {

bool is_networked(const std::string& dir) {
  return fs::exists(fs::path(dir) / "master" / "recording.pb") &&
         fs::exists(fs::path(dir) / "slave" / "recording.pb");
}

// Each side recorded its own half; metrics::merge_sides joins them on the step time, padding a
// side that has no record of a step (a restart, an early end), and says so.
teleop::recording::Contents merge_sides(const std::string& dir, teleop::metrics::NetworkMetrics& net) {
  teleop::recording::Contents m =
      teleop::recording::read((fs::path(dir) / "master" / "recording.pb").string());
  teleop::recording::Contents s =
      teleop::recording::read((fs::path(dir) / "slave" / "recording.pb").string());
  for (const auto& [side, c] : {std::pair<const char*, const teleop::recording::Contents*>{
                                    "master", &m},
                                {"slave", &s}}) {
    if (!c->complete) {
      std::cerr << "teleop-report: " << dir << ": the " << side << "'s recording is "
                << (c->truncated ? "truncated" : "unfinished (no footer)") << " after "
                << c->steps.size()
                << " steps: that side did not end cleanly; reporting what was recorded\n";
    }
  }
  teleop::metrics::Merged merged = teleop::metrics::merge_sides(m, s);
  for (const std::string& note : merged.notes)
    std::cerr << "teleop-report: " << dir << ": " << note << "\n";
  net = merged.network;
  auto loss = [&](const char* side) {
    const fs::path p = fs::path(dir) / side / "packets_in.csv";
    if (!fs::exists(p)) return 0.0;
    const std::vector<teleop::netem::TraceRow> rows = teleop::netem::load_trace(p.string());
    std::size_t drops = 0;
    for (const auto& row : rows) drops += row.drop;
    return rows.empty() ? 0.0 : static_cast<double>(drops) / static_cast<double>(rows.size());
  };
  net.loss_fwd = loss("slave");
  net.loss_bwd = loss("master");
  for (const char* side : {"master", "slave"}) {
    const fs::path p = fs::path(dir) / side / "side.json";
    if (fs::exists(p)) {
      net.samples_rejected += static_cast<std::uint64_t>(
          teleop::json::read_json_file(p.string())["samples_rejected"].num());
    }
  }
  return merged.run;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "teleop-report: reads each RUN_DIR/recording.pb (from teleop-sim), or RUN_DIR/master/ and\n"
      "RUN_DIR/slave/ (a networked run: the two sides' recordings are merged step by step),\n"
      "recomputes trajectory.csv and metrics.json with the same code as the simulator, and draws\n"
      "the paper's figures (errors, velocities, torques, q_m vs q_s, delays) side by side as PNG,\n"
      "with a short report.md, into --out."};
  std::vector<std::string> runs;
  std::string out_dir, title = "Teleoperation run report";
  app.add_option("RUN_DIR", runs, "run directories (each with recording.pb)")->required();
  app.add_option("--out", out_dir, "output directory")->required();
  app.add_option("--title", title, "report title");
  std::vector<std::string> given_labels;
  app.add_option("--label", given_labels,
                 "a name per run, in order (default: the controller, -networked for a pair)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    for (const std::string& dir : runs) {
      if (!fs::exists(fs::path(dir) / "recording.pb") && !is_networked(dir)) {
        std::cerr
            << "teleop-report: " << dir
            << ": no recording.pb, nor master/ and slave/ recordings (is it a run directory?)\n";
        return 2;
      }
    }
    fs::create_directories(out_dir);
    std::vector<teleop::report::RunInput> inputs;
    std::set<std::string> labels;
    if (!given_labels.empty() && given_labels.size() != runs.size()) {
      std::cerr << "teleop-report: --label given " << given_labels.size() << " times for "
                << runs.size() << " runs\n";
      return 2;
    }
    for (std::size_t run_index = 0; run_index < runs.size(); ++run_index) {
      const std::string& dir = runs[run_index];
      std::optional<teleop::metrics::NetworkMetrics> net;
      teleop::recording::Contents c;
      if (is_networked(dir)) {
        net.emplace();
        c = merge_sides(dir, *net);
      } else {
        c = teleop::recording::read((fs::path(dir) / "recording.pb").string());
      }
      if (!c.complete && !net) {
        std::cerr << "teleop-report: " << dir << ": recording "
                  << (c.truncated ? "truncated" : "unfinished (no footer)") << " after "
                  << c.steps.size()
                  << " steps (the run did not end cleanly); reporting what was recorded\n";
      }
      if (c.steps.empty()) {
        std::cerr << "teleop-report: " << dir << ": the recording holds no steps\n";
        return 1;
      }
      std::string label = c.header.controller.empty() ? "run" : c.header.controller;
      if (net) label += "-networked";
      if (!given_labels.empty()) label = given_labels[run_index];
      if (labels.count(label)) label += "-" + fs::path(dir).filename().string();
      labels.insert(label);
      const fs::path run_out = fs::path(out_dir) / label;
      fs::create_directories(run_out);
      teleop::metrics::TrajectoryCsv csv(
          (run_out / "trajectory.csv").string(), c.header.dof,
          teleop::metrics::decimation_for(c.header.log_period_s, c.header.step_s));
      teleop::metrics::MetricsAccumulator acc(
          c.header.controller,
          {c.header.late_from_s, c.header.settle_tol_rad, c.header.bound_limit, c.header.step_s});
      for (const teleop::recording::StepRecord& s : c.steps) {
        csv.add(s);
        acc.add(s);
      }
      csv.close();
      teleop::metrics::Metrics m = acc.finish();
      m.network = net;
      std::ofstream((run_out / "metrics.json").string()) << teleop::metrics::to_json(m);
      for (const std::string& w : teleop::metrics::empty_figure_warnings(m))
        std::cerr << "teleop-report: " << dir << ": warning: " << w << "\n";
      inputs.push_back({label, run_out.string(), teleop::metrics::to_pairs(m)});
    }
    const teleop::report::ReportResult r = teleop::report::write_report(inputs, out_dir, title);
    std::cerr << "teleop-report: wrote " << r.report_md << " and " << r.figures.size()
              << " figures\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "teleop-report: " << e.what() << "\n";
    return 1;
  }
}
