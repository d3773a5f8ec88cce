// teleop-report: recordings -> trajectory.csv, metrics.json, the paper's figures, report.md.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <set>

#include "teleop/recording/recording.hpp"
#include "teleop/report/report.hpp"
#include "teleop/sim/metrics.hpp"
#include "teleop/sim/trajectory_csv.hpp"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  CLI::App app{
      "teleop-report: reads each RUN_DIR/recording.pb (from teleop-sim or a networked run),\n"
      "recomputes trajectory.csv and metrics.json with the same code as the simulator, and draws\n"
      "the paper's figures (errors, velocities, torques, q_m vs q_s, delays) side by side as PNG,\n"
      "with a short report.md, into --out."};
  std::vector<std::string> runs;
  std::string out_dir, title = "Teleoperation run report";
  app.add_option("RUN_DIR", runs, "run directories (each with recording.pb)")->required();
  app.add_option("--out", out_dir, "output directory")->required();
  app.add_option("--title", title, "report title");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    for (const std::string& dir : runs) {
      if (!fs::exists(fs::path(dir) / "recording.pb")) {
        std::cerr << "teleop-report: " << dir << ": no recording.pb (is it a run directory?)\n";
        return 2;
      }
    }
    fs::create_directories(out_dir);
    std::vector<teleop::report::RunInput> inputs;
    std::set<std::string> labels;
    for (const std::string& dir : runs) {
      const teleop::recording::Contents c =
          teleop::recording::read((fs::path(dir) / "recording.pb").string());
      if (c.truncated) {
        std::cerr << "teleop-report: " << dir << ": recording truncated after " << c.steps.size()
                  << " steps (the run did not end cleanly); reporting what was recorded\n";
      }
      if (c.steps.empty()) {
        std::cerr << "teleop-report: " << dir << ": the recording holds no steps\n";
        return 1;
      }
      std::string label = c.header.controller.empty() ? "run" : c.header.controller;
      if (labels.count(label)) label += "-" + fs::path(dir).filename().string();
      labels.insert(label);
      const fs::path run_out = fs::path(out_dir) / label;
      fs::create_directories(run_out);
      teleop::sim::TrajectoryCsv csv(
          (run_out / "trajectory.csv").string(), c.header.dof,
          teleop::sim::decimation_for(c.header.log_period_s, c.header.step_s));
      teleop::sim::MetricsAccumulator acc(
          c.header.controller,
          {c.header.late_from_s, c.header.settle_tol_rad, c.header.bound_limit, c.header.step_s});
      for (const teleop::recording::StepRecord& s : c.steps) {
        csv.add(s);
        acc.add(s);
      }
      csv.close();
      const teleop::sim::Metrics m = acc.finish();
      std::ofstream((run_out / "metrics.json").string()) << teleop::sim::to_json(m);
      inputs.push_back({label, run_out.string(), teleop::sim::to_pairs(m)});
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
