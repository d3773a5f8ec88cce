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
#include "teleop/sim/metrics.hpp"
#include "teleop/sim/trajectory_csv.hpp"

namespace fs = std::filesystem;

namespace {

bool is_networked(const std::string& dir) {
  return fs::exists(fs::path(dir) / "master" / "recording.pb") &&
         fs::exists(fs::path(dir) / "slave" / "recording.pb");
}

// Each side recorded its own half; records are joined on the step time (a side that rejoined
// after a restart starts later than the other).
teleop::recording::Contents merge_sides(const std::string& dir, teleop::sim::NetworkMetrics& net) {
  using teleop::recording::StepRecord;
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
  const double h = m.header.step_s > 0 ? m.header.step_s : 1e-3;
  auto first_k = [h](const teleop::recording::Contents& c) {
    return c.steps.empty() ? 0 : std::llround(c.steps.front().t / h);
  };
  const long long k0 = std::max(first_k(m), first_k(s));
  const std::size_t skip_m = static_cast<std::size_t>(k0 - first_k(m));
  const std::size_t skip_s = static_cast<std::size_t>(k0 - first_k(s));
  if (skip_m >= m.steps.size() || skip_s >= s.steps.size()) {
    m.steps.clear();
    s.steps.clear();
  } else {
    m.steps.erase(m.steps.begin(), m.steps.begin() + static_cast<std::ptrdiff_t>(skip_m));
    s.steps.erase(s.steps.begin(), s.steps.begin() + static_cast<std::ptrdiff_t>(skip_s));
  }
  if (skip_m + skip_s > 0) {
    std::cerr << "teleop-report: " << dir << ": the sides' recordings start apart; joining from t = "
              << static_cast<double>(k0) * h << " s\n";
  }
  const std::size_t n = std::min(m.steps.size(), s.steps.size());
  std::vector<double> fwd, bwd, err;
  std::size_t late = 0;
  std::int64_t last_m = -1, last_s = -1;
  for (std::size_t k = 0; k < n; ++k) {
    StepRecord& r = m.steps[k];
    const StepRecord& o = s.steps[k];
    r.qs = o.qs;
    r.dqs = o.dqs;
    r.es = o.es;
    r.des = o.des;
    r.ss = o.ss;
    r.fs = o.fs;
    r.fe = o.fe;
    r.ws_norm = o.ws_norm;
    r.dtm = o.dtm;
    r.mode_s = o.mode_s;
    r.limits_s = o.limits_s;
    late += (r.lateness_s > m.header.step_s) + (o.lateness_s > m.header.step_s);
    // Each newly received sample once: its true delay and the estimate's error.
    if (r.remote_seq != last_m && r.remote_seq >= 0 && std::isfinite(r.dt_true_s)) {
      bwd.push_back(r.dt_true_s);
      err.push_back(std::abs(r.dt_est_s - r.dt_true_s) * 1e3);
    }
    if (o.remote_seq != last_s && o.remote_seq >= 0 && std::isfinite(o.dt_true_s)) {
      fwd.push_back(o.dt_true_s);
      err.push_back(std::abs(o.dt_est_s - o.dt_true_s) * 1e3);
    }
    last_m = r.remote_seq;
    last_s = o.remote_seq;
  }
  m.steps.resize(n);
  const teleop::sim::Percentiles f = teleop::sim::percentiles(fwd),
                                 b = teleop::sim::percentiles(bwd);
  net.delay_fwd_ms = {f.p50 * 1e3, f.p99 * 1e3, f.max * 1e3};
  net.delay_bwd_ms = {b.p50 * 1e3, b.p99 * 1e3, b.max * 1e3};
  const teleop::sim::Percentiles e = teleop::sim::percentiles(err);
  net.delay_est_error_p50_ms = e.p50;
  net.delay_est_error_p99_ms = e.p99;
  net.deadline_miss_ratio = n ? static_cast<double>(late) / static_cast<double>(2 * n) : 0.0;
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
  return m;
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
      std::optional<teleop::sim::NetworkMetrics> net;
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
      teleop::sim::Metrics m = acc.finish();
      m.network = net;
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
