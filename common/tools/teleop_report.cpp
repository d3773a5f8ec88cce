// teleop-report: recordings -> trajectory.csv, metrics.json, the paper's figures, report.md.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "teleop/cli/cli.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/core/json.hpp"
#include "teleop/core/log.hpp"
#include "teleop/metrics/header.hpp"
#include "teleop/metrics/merge.hpp"
#include "teleop/metrics/metrics.hpp"
#include "teleop/metrics/rt_floor.hpp"
#include "teleop/metrics/run_outputs.hpp"
#include "teleop/metrics/trajectory_csv.hpp"
#include "teleop/netem/link.hpp"
#include "teleop/recording/recording.hpp"
#include "teleop/report/report.hpp"

namespace fs = std::filesystem;

namespace {

namespace log = teleop::log;

constexpr const char* kProg = "teleop-report";

bool is_networked(const std::string& dir) {
  return fs::exists(teleop::recording::path_in((fs::path(dir) / "master").string())) &&
         fs::exists(teleop::recording::path_in((fs::path(dir) / "slave").string()));
}

// Each side recorded its own half; metrics::merge_sides joins them on the step time, padding a
// side that has no record of a step (a restart, an early end), and says so in `notes`.
teleop::metrics::Merged merge_sides(const std::string& dir, std::vector<std::string>& notes) {
  teleop::recording::Contents m =
      teleop::recording::read(teleop::recording::path_in((fs::path(dir) / "master").string()));
  teleop::recording::Contents s =
      teleop::recording::read(teleop::recording::path_in((fs::path(dir) / "slave").string()));
  for (const auto& [side, c] :
       {std::pair<const char*, const teleop::recording::Contents*>{"master", &m}, {"slave", &s}}) {
    if (!c->complete) {
      notes.push_back(std::string("the ") + side + "'s recording is " +
                      (c->truncated ? "truncated" : "unfinished (no footer)") + " after " +
                      std::to_string(c->steps.size()) +
                      " steps: that side did not end cleanly; reporting what was recorded (" +
                      c->status + ")");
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

// The scenario text with its trace_file fields left out: the windows do not depend on them, and
// a relative path in them was resolved against a directory of the run's host, not this one's.
std::string without_trace_files(const std::string& text) {
  static const std::regex kTrace(R"re(trace_file:\s*"(?:[^"\\]|\\.)*")re");
  return std::regex_replace(text, kTrace, "");
}

// The scenario's name and windows (the operator's pushes, the contacts, the outages): as the
// recording's header carries them, resolved when the run started. A recording made before the
// header carried them: from its scenario text, its trace files not opened. When neither gives
// them, a note for report.md says so. Sets `name` when known.
std::vector<teleop::recording::ScenarioWindow> scenario_windows_of(
    const std::string& dir, const teleop::recording::HeaderInfo& h, std::string& name,
    std::vector<std::string>& notes) {
  if (h.has_scenario_summary) {
    name = h.scenario_name;
    return h.scenario_windows;
  }
  try {
    const teleop::config::Scenario sc =
        teleop::config::parse_scenario(without_trace_files(h.scenario_text), h.scenario_path);
    name = sc.name;
    log::info(kProg,
              "%s: the recording predates the scenario summary in its header; its windows are "
              "read from its scenario text",
              dir.c_str());
    return teleop::metrics::scenario_windows(sc);
  } catch (const std::exception& e) {
    std::string why = e.what();
    while (!why.empty() && why.back() == '\n') why.pop_back();
    for (char& ch : why) ch = ch == '\n' ? ';' : ch;
    notes.push_back(
        "the scenario's event windows (operator, contacts, outages) are not marked: the "
        "recording (made before recordings carried them) holds a scenario text that does not "
        "load (" +
        why + ")");
    return {};
  }
}

// The scenario's event windows (scenario_windows_of) and the run's safety holds, as bands for
// the figures.
std::vector<teleop::report::EventWindow> events_of(const std::string& dir,
                                                   const teleop::recording::Contents& c,
                                                   std::string& name,
                                                   std::vector<std::string>& notes) {
  std::vector<teleop::report::EventWindow> ev;
  for (const teleop::recording::ScenarioWindow& w : scenario_windows_of(dir, c.header, name, notes))
    ev.push_back({w.t_start_s, w.t_end_s, w.kind, false});
  const double h = c.header.step_s > 0 ? c.header.step_s : 1e-3;
  for (const bool master : {true, false}) {
    bool in = false;
    double t0 = 0.0;
    for (const teleop::recording::StepRecord& r : c.steps) {
      const teleop::Side side = master ? teleop::Side::kMaster : teleop::Side::kSlave;
      const bool held = r.has(side) && r.of(side).mode != 0;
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

struct Args {
  std::vector<std::string> runs;
  std::string out_dir, title;
  std::vector<std::string> labels;
};

void add_options(CLI::App& app, Args& a) {
  app.add_option("RUN_DIR", a.runs,
                 "run directories (each with recording.mcap, or the older recording.pb)")
      ->required();
  app.add_option("--out", a.out_dir, "output directory")->required();
  app.add_option("--title", a.title,
                 "report title (default: the scenario's name and the controllers, e.g.\n"
                 "\"case3_environment_contact, aftc\")");
  app.add_option("--label", a.labels,
                 "a name per run, in order (default: the controller, -networked for a pair; a\n"
                 "name taken already gets the run directory's name, then -2, -3, ...)");
}

// One run's recording: read from RUN_DIR/recording.mcap, or merged from the two sides'.
struct LoadedRun {
  std::optional<teleop::metrics::Merged> merged;  // a networked run
  teleop::recording::Contents single;             // else
  std::vector<std::string> notes;
  const teleop::recording::Contents& contents() const { return merged ? merged->run : single; }
  std::optional<teleop::metrics::NetworkMetrics> network() const {
    return merged ? std::optional(merged->network) : std::nullopt;
  }
};

LoadedRun load_run(const std::string& dir) {
  LoadedRun run;
  if (is_networked(dir)) {
    run.merged = merge_sides(dir, run.notes);
  } else {
    run.single = teleop::recording::read(teleop::recording::path_in(dir));
    const teleop::recording::Contents& c = run.single;
    if (!c.complete) {
      run.notes.push_back(
          std::string("recording ") + (c.truncated ? "truncated" : "unfinished (no footer)") +
          " after " + std::to_string(c.steps.size()) +
          " steps (the run did not end cleanly); reporting what was recorded (" + c.status + ")");
    }
  }
  return run;
}

// trajectory.csv and metrics.json of the run into `run_out`, recomputed from its steps, and a
// wave run's channel energy at every step (wave_energy.csv, for its figure).
teleop::metrics::Metrics write_run_outputs(
    const teleop::recording::Contents& c, const std::optional<teleop::metrics::NetworkMetrics>& net,
    const fs::path& run_out) {
  teleop::metrics::RunOutputs::Files files;
  files.recording = false;
  files.wave_energy = true;
  teleop::metrics::RunOutputs out(run_out.string(), c.header, files);
  for (const teleop::recording::StepRecord& s : c.steps) out.add(s);
  const teleop::metrics::Metrics m = out.finish(net);
  return m;
}

// The run's warnings for report.md (and stderr): a side that ended early first, then the merge's
// notes, deadline misses, empty figures.
void add_notes(const std::string& dir, const LoadedRun& run, const teleop::metrics::Metrics& m,
               const teleop::metrics::RtFloor& floor, std::vector<std::string>& notes) {
  if (run.merged) {
    const std::string early = ended_early_note(dir, *run.merged, m);
    if (!early.empty()) notes.insert(notes.begin(), early);
    const std::string late =
        teleop::metrics::deadline_warning(run.merged->network.deadline_miss_ratio, floor);
    if (!late.empty()) notes.push_back(late);
  }
  for (const std::string& w : teleop::metrics::empty_figure_warnings(m)) notes.push_back(w);
}

// What the runs read so far give the default title, and the labels and folders taken.
struct Seen {
  std::set<std::string> labels, dirs;
  std::vector<std::string> names, kinds;  // in order of appearance
  void add_once(std::vector<std::string>& v, const std::string& x) {
    if (!x.empty() && std::find(v.begin(), v.end(), x) == v.end()) v.push_back(x);
  }
};

// `label` as a folder name under --out: letters, digits, '.', '-', '_' kept, anything else '_';
// never empty, "." or "..".
std::string folder_name(const std::string& label) {
  std::string out;
  for (const char ch : label) {
    const auto c = static_cast<unsigned char>(ch);
    out += std::isalnum(c) || ch == '.' || ch == '-' || ch == '_' ? ch : '_';
  }
  if (out.empty() || out.find_first_not_of('.') == std::string::npos) out = "run" + out;
  return out;
}

// The run's label: --label's, else the controller (-networked for a pair); made unique with the
// directory's name, then with a number (-2, -3, ...), so that no two runs share a label or a
// folder under --out.
std::string label_of(const Args& a, std::size_t run_index, const teleop::recording::Contents& c,
                     bool networked, Seen& seen) {
  std::string base = c.header.controller.empty() ? "run" : c.header.controller;
  if (networked) base += "-networked";
  if (!a.labels.empty()) base = a.labels[run_index];
  auto taken = [&](const std::string& l) {
    return seen.labels.count(l) != 0 || seen.dirs.count(folder_name(l)) != 0;
  };
  std::string label = base;
  if (taken(label)) {
    fs::path dir = fs::path(a.runs[run_index]).lexically_normal();
    if (!dir.has_filename()) dir = dir.parent_path();  // a trailing '/'
    const std::string dir_name = dir.filename().string();
    label = dir_name.empty() || dir_name == base ? base : base + "-" + dir_name;
    for (int k = 2; taken(label); ++k) label = base + "-" + std::to_string(k);
  }
  seen.labels.insert(label);
  seen.dirs.insert(folder_name(label));
  return label;
}

// Reads run `run_index`, writes its trajectory.csv and metrics.json under --out, returns what
// the figures need; nothing when its recording holds no steps (said on stderr).
std::optional<teleop::report::RunInput> prepare_run(const Args& a, std::size_t run_index,
                                                    const teleop::metrics::RtFloor& floor,
                                                    Seen& seen) {
  const std::string& dir = a.runs[run_index];
  LoadedRun run = load_run(dir);
  const teleop::recording::Contents& c = run.contents();
  if (c.steps.empty()) {
    log::error(kProg, "%s: the recording holds no steps", dir.c_str());
    return std::nullopt;
  }
  const bool networked = run.merged.has_value();
  std::string name;
  std::vector<std::string> notes = std::move(run.notes);
  std::vector<teleop::report::EventWindow> events = events_of(dir, c, name, notes);
  if (name.empty()) name = fs::path(c.header.scenario_path).stem().string();
  seen.add_once(seen.names, name);
  seen.add_once(seen.kinds, c.header.controller + (networked ? " networked" : ""));
  const std::string label = label_of(a, run_index, c, networked, seen);
  const fs::path run_out = fs::path(a.out_dir) / folder_name(label);
  const teleop::metrics::Metrics m = write_run_outputs(c, run.network(), run_out);
  add_notes(dir, run, m, floor, notes);
  for (const std::string& note : notes) log::warn(kProg, "%s: %s", dir.c_str(), note.c_str());
  teleop::report::RunInput in;
  in.label = label;
  in.controller = c.header.controller;
  in.run_dir = run_out.string();
  in.metrics = teleop::metrics::to_pairs(m);
  in.events = std::move(events);
  in.source_dir = dir;
  in.notes = std::move(notes);
  in.late_from_s = c.header.late_from_s;
  in.settle_tol_rad = c.header.settle_tol_rad;
  return in;
}

// "scenario / other, aftc vs ftc networked" from the runs' scenario names and controllers.
std::string default_title(const Seen& seen) {
  auto join = [](const std::vector<std::string>& v, const char* sep) {
    std::string out;
    for (const std::string& x : v) out += (out.empty() ? "" : sep) + x;
    return out;
  };
  std::string title = seen.names.empty() ? "Teleoperation run" : join(seen.names, " / ");
  if (!seen.kinds.empty()) title += ", " + join(seen.kinds, " vs ");
  return title;
}

int report(Args& a) {
  for (const std::string& dir : a.runs) {
    if (!fs::exists(teleop::recording::path_in(dir)) && !is_networked(dir)) {
      log::error(
          kProg,
          "%s: no recording.mcap, nor master/ and slave/ recordings (is it a run directory?)",
          dir.c_str());
      return 2;
    }
  }
  fs::create_directories(a.out_dir);
  const teleop::metrics::RtFloor floor = teleop::metrics::rt_floor();
  if (!a.labels.empty() && a.labels.size() != a.runs.size()) {
    log::error(kProg, "--label given %zu times for %zu runs", a.labels.size(), a.runs.size());
    return 2;
  }
  std::vector<teleop::report::RunInput> inputs;
  Seen seen;
  for (std::size_t run_index = 0; run_index < a.runs.size(); ++run_index) {
    std::optional<teleop::report::RunInput> in = prepare_run(a, run_index, floor, seen);
    if (!in) return 1;
    inputs.push_back(std::move(*in));
  }
  if (a.title.empty()) a.title = default_title(seen);
  const teleop::report::ReportResult r = teleop::report::write_report(inputs, a.out_dir, a.title);
  log::info(kProg, "wrote %s and %zu figures", r.report_md.c_str(), r.figures.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "teleop-report: reads each RUN_DIR/recording.mcap (from teleop-sim; a run made before MCAP:\n"
      "recording.pb), or RUN_DIR/master/ and\n"
      "RUN_DIR/slave/ (a networked run: the two sides' recordings are merged step by step),\n"
      "recomputes trajectory.csv and metrics.json with the same code as the simulator, and draws\n"
      "the paper's figures (errors, velocities, torques, q_m vs q_s, delays) side by side as PNG,\n"
      "with a short report.md, into --out."};
  Args a;
  add_options(app, a);
  if (const std::optional<int> code = teleop::cli::parse(app, argc, argv)) return *code;
  return teleop::cli::run(
      kProg, [&] { return report(a); }, teleop::cli::ConfigErrors::kFailure);
}
