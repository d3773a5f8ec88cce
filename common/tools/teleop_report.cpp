// teleop-report: recordings -> trajectory.csv, metrics.json, the paper's figures, report.md.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>

#include "teleop/config/scenario.hpp"
#include "teleop/core/json.hpp"
#include "teleop/metrics/merge.hpp"
#include "teleop/metrics/metrics.hpp"
#include "teleop/metrics/rt_floor.hpp"
#include "teleop/metrics/trajectory_csv.hpp"
#include "teleop/netem/link.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/report/report.hpp"

namespace fs = std::filesystem;

namespace {

bool is_networked(const std::string& dir) {
  return fs::exists(fs::path(dir) / "master" / "recording.pb") &&
         fs::exists(fs::path(dir) / "slave" / "recording.pb");
}

// Each side recorded its own half; metrics::merge_sides joins them on the step time, padding a
// side that has no record of a step (a restart, an early end), and says so in `notes`.
teleop::metrics::Merged merge_sides(const std::string& dir, std::vector<std::string>& notes) {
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
  for (const std::string& note : merged.notes) notes.push_back(note);
  auto loss = [&](const char* side) {
    const fs::path p = fs::path(dir) / side / "packets_in.csv";
    if (!fs::exists(p)) return 0.0;
    const std::vector<teleop::netem::TraceRow> rows = teleop::netem::load_trace(p.string());
    std::size_t drops = 0;
    for (const auto& row : rows) drops += row.drop;
    return rows.empty() ? 0.0 : static_cast<double>(drops) / static_cast<double>(rows.size());
  };
  merged.network.loss_fwd = loss("slave");
  merged.network.loss_bwd = loss("master");
  for (const char* side : {"master", "slave"}) {
    const fs::path p = fs::path(dir) / side / "side.json";
    if (fs::exists(p)) {
      merged.network.samples_rejected += static_cast<std::uint64_t>(
          teleop::json::read_json_file(p.string())["samples_rejected"].num());
    }
  }
  return merged;
}

// The scenario's event windows (the operator's pushes, the contacts, the outages) and the run's
// safety holds, as bands for the figures. Sets `name` to the scenario's name when its text parses.
std::vector<teleop::report::EventWindow> events_of(const teleop::recording::Contents& c,
                                                   std::string& name) {
  std::vector<teleop::report::EventWindow> ev;
  try {
    const teleop::config::Scenario sc =
        teleop::config::parse_scenario(c.header.scenario_text, c.header.scenario_path);
    name = sc.name;
    for (const auto& w : sc.op.torque) ev.push_back({w.t_start_s, w.t_end_s, "operator", false});
    for (const auto& w : sc.op.impedance) ev.push_back({w.t_start_s, w.t_end_s, "operator", false});
    for (const auto& w : sc.environment.passive)
      ev.push_back({w.t_start_s, w.t_end_s, "contact (passive)", false});
    for (const auto& w : sc.environment.torque)
      ev.push_back({w.t_start_s, w.t_end_s, "contact (non-passive)", false});
    for (const auto& [dir, link] : {std::pair{"forward", &sc.network.forward.link},
                                    std::pair{"backward", &sc.network.backward.link}}) {
      if (link->outage.duration_s > 0.0) {
        ev.push_back({link->outage.start_s, link->outage.start_s + link->outage.duration_s,
                      std::string("outage, ") + dir, false});
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "teleop-report: the recording's scenario does not load here (" << e.what()
              << "): its event windows are not marked\n";
  }
  const double h = c.header.step_s > 0 ? c.header.step_s : 1e-3;
  for (const bool master : {true, false}) {
    bool in = false;
    double t0 = 0.0;
    for (const teleop::recording::StepRecord& r : c.steps) {
      const bool held =
          (master ? r.has_master : r.has_slave) && (master ? r.mode_m : r.mode_s) != 0;
      if (held && !in) t0 = r.t;
      if (!held && in) ev.push_back({t0, r.t, master ? "hold, master" : "hold, slave", true});
      in = held;
    }
    if (in) ev.push_back({t0, c.steps.back().t + h, master ? "hold, master" : "hold, slave", true});
  }
  return ev;
}

// The warning for a side that ended early, with why (its side.json) and the survivor's hold;
// empty when neither did.
std::string ended_early_note(const std::string& dir, const teleop::metrics::Merged& merged,
                             const teleop::metrics::Metrics& m) {
  const std::string early = teleop::metrics::ended_early(merged);
  if (early.empty()) return "";
  const bool master_gone = merged.master.last_t < merged.slave.last_t;
  const fs::path side_json = fs::path(dir) / (master_gone ? "master" : "slave") / "side.json";
  std::string why = " (it wrote no side.json: it did not end cleanly)";
  if (fs::exists(side_json)) {
    why.clear();
    const teleop::json::Json j = teleop::json::read_json_file(side_json.string());
    if (j.has("stopped") && j["stopped"].has("signal"))
      why = " (stopped by " + j["stopped"]["signal"].str + ")";
  }
  const std::size_t entries = master_gone ? m.safe_hold_entries_slave : m.safe_hold_entries_master;
  char hold[120];
  std::snprintf(hold, sizeof hold, "safe hold %.2f s in %zu %s",
                master_gone ? m.safe_hold_s_slave : m.safe_hold_s_master, entries,
                entries == 1 ? "entry" : "entries");
  return early + why + "; the " + (master_gone ? "slave" : "master") +
         "'s figures cover its whole run (" + hold + ")";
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
  std::string out_dir, title;
  app.add_option("RUN_DIR", runs, "run directories (each with recording.pb)")->required();
  app.add_option("--out", out_dir, "output directory")->required();
  app.add_option("--title", title,
                 "report title (default: the scenario's name and the controllers, e.g.\n"
                 "\"case3_environment_contact, aftc\")");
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
    std::vector<std::string> names, kinds;  // for the default title, in order of appearance
    auto add_once = [](std::vector<std::string>& v, const std::string& x) {
      if (!x.empty() && std::find(v.begin(), v.end(), x) == v.end()) v.push_back(x);
    };
    const teleop::metrics::RtFloor floor = teleop::metrics::rt_floor();
    if (!given_labels.empty() && given_labels.size() != runs.size()) {
      std::cerr << "teleop-report: --label given " << given_labels.size() << " times for "
                << runs.size() << " runs\n";
      return 2;
    }
    for (std::size_t run_index = 0; run_index < runs.size(); ++run_index) {
      const std::string& dir = runs[run_index];
      std::optional<teleop::metrics::NetworkMetrics> net;
      std::vector<std::string> notes;
      std::optional<teleop::metrics::Merged> merged;
      teleop::recording::Contents single;
      if (is_networked(dir)) {
        merged = merge_sides(dir, notes);
        net = merged->network;
      } else {
        single = teleop::recording::read((fs::path(dir) / "recording.pb").string());
      }
      const teleop::recording::Contents& c = merged ? merged->run : single;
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
      std::string name;
      std::vector<teleop::report::EventWindow> events = events_of(c, name);
      if (name.empty()) name = fs::path(c.header.scenario_path).stem().string();
      add_once(names, name);
      add_once(kinds, c.header.controller + (net ? " networked" : ""));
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
      if (merged) {
        const std::string early = ended_early_note(dir, *merged, m);
        if (!early.empty()) notes.insert(notes.begin(), early);
        const std::string late = teleop::metrics::deadline_warning(net->deadline_miss_ratio, floor);
        if (!late.empty()) notes.push_back(late);
      }
      for (const std::string& w : teleop::metrics::empty_figure_warnings(m)) notes.push_back(w);
      for (const std::string& note : notes)
        std::cerr << "teleop-report: warning: " << dir << ": " << note << "\n";
      teleop::report::RunInput in;
      in.label = label;
      in.run_dir = run_out.string();
      in.metrics = teleop::metrics::to_pairs(m);
      in.events = std::move(events);
      in.source_dir = dir;
      in.notes = std::move(notes);
      in.late_from_s = c.header.late_from_s;
      in.settle_tol_rad = c.header.settle_tol_rad;
      inputs.push_back(std::move(in));
    }
    if (title.empty()) {
      auto join = [](const std::vector<std::string>& v, const char* sep) {
        std::string out;
        for (const std::string& x : v) out += (out.empty() ? "" : sep) + x;
        return out;
      };
      title = names.empty() ? "Teleoperation run" : join(names, " / ");
      if (!kinds.empty()) title += ", " + join(kinds, " vs ");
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
