// report.md: the runs' warnings, the metrics table for people, the figures, the input folders.
#include "report_md.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <sstream>

#include "gnuplot.hpp"
#include "teleop/core/json.hpp"

namespace teleop::report::detail {
namespace {

// A JSON value for people: numbers to 4 significant digits (metrics.json keeps them all),
// whole numbers and anything from 1000 up as integers, strings without their quotes, null as n/a.
std::string human_value(const json::Json& j) {
  switch (j.type) {
    case json::Json::Type::kNumber: {
      char b[32];
      const double v = j.number;
      if (std::abs(v) >= 1000.0 || (v == std::floor(v) && std::abs(v) < 1e15))
        std::snprintf(b, sizeof b, "%.0f", v);
      else
        std::snprintf(b, sizeof b, "%.4g", v);
      return b;
    }
    case json::Json::Type::kString:
      return j.str;
    case json::Json::Type::kBool:
      return j.b ? "true" : "false";
    case json::Json::Type::kNull:
      return "n/a";
    default:
      return "";
  }
}

// A parsed metric as the table's rows: (key, text) for a value; for an object one row per
// member, "key member" (percentiles in their natural order p50, p99, max, then the others by
// name), so that every cell holds one figure however many runs stand side by side.
void json_rows(const std::string& key, const json::Json& j,
               std::vector<std::pair<std::string, std::string>>& out) {
  if (j.type != json::Json::Type::kObject) {
    out.emplace_back(key, human_value(j));
    return;
  }
  for (const char* k : {"p50", "p99", "max"})
    if (j.has(k)) json_rows(key + " " + k, j[k], out);
  for (const auto& [k, v] : j.object)
    if (k != "p50" && k != "p99" && k != "max") json_rows(key + " " + k, v, out);
}

// One metric's rows (json_rows); text that is not JSON is shown as given.
void table_rows(const std::string& key, const std::string& json_text,
                std::vector<std::pair<std::string, std::string>>& out) {
  json::Json j;
  try {
    j = json::JsonParser(json_text).parse();
  } catch (const std::exception&) {
    out.emplace_back(key, json_text);
    return;
  }
  json_rows(key, j, out);
}

// A Markdown table cell: one line, '|' escaped.
std::string md_cell(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

// The metrics table: one row per key (an object's members each on their own row; the union of
// the runs' keys in order of first appearance), one column per run, "-" where a run lacks the key.
void metrics_table(std::ostream& md, const std::vector<RunInput>& runs) {
  std::vector<std::vector<std::pair<std::string, std::string>>> cells(runs.size());
  std::vector<std::string> keys;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    for (const auto& [key, value] : runs[r].metrics) table_rows(key, value, cells[r]);
    for (const auto& kv : cells[r])
      if (std::find(keys.begin(), keys.end(), kv.first) == keys.end()) keys.push_back(kv.first);
  }
  if (keys.empty()) {
    md << "No metrics were given.\n";
    return;
  }
  md << "| metric |";
  for (std::size_t r = 0; r < runs.size(); ++r) md << " " << md_cell(run_label(runs[r], r)) << " |";
  md << "\n|---|";
  for (std::size_t r = 0; r < runs.size(); ++r) md << "---|";
  md << "\n";
  for (const std::string& key : keys) {
    md << "| " << md_cell(key) << " |";
    for (const auto& run_cells : cells) {
      const auto it = std::find_if(run_cells.begin(), run_cells.end(),
                                   [&key](const auto& kv) { return kv.first == key; });
      md << " " << (it == run_cells.end() ? std::string("-") : md_cell(it->second)) << " |";
    }
    md << "\n";
  }
}

// "2.5" for a time in s, to the ms.
std::string seconds(double t) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", t);
  std::string out = b;
  while (out.back() == '0') out.pop_back();
  if (out.back() == '.') out.pop_back();
  return out;
}

// The windows the figures shade, per run: the scenario's (operator, contacts, outages) and the
// run's own safety holds; at most kMaxPerKind of one kind listed, then how many more and their
// total length. A window outside the run's span is listed and said to be so.
void event_table(std::ostream& md, const std::vector<RunInput>& runs,
                 const std::vector<Trajectory>& trs) {
  constexpr std::size_t kMaxPerKind = 10;
  md << "\n## Event windows\n\nShaded on every time plot: the scenario's windows (operator, "
        "contacts, outages) as bands, the run's safety holds as a strip along the bottom.\n\n"
     << "| run | window | from [s] | to [s] |\n|---|---|---|---|\n";
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const std::string label = md_cell(run_label(runs[r], r));
    const ColumnStats& t = trs[r].stats_of("t");
    if (runs[r].events.empty()) md << "| " << label << " | none | | |\n";
    std::vector<std::string> kinds;
    for (const EventWindow& e : runs[r].events)
      if (std::find(kinds.begin(), kinds.end(), e.kind) == kinds.end()) kinds.push_back(e.kind);
    for (const std::string& kind : kinds) {
      std::size_t listed = 0, more = 0;
      double more_s = 0.0;
      for (const EventWindow& e : runs[r].events) {
        if (e.kind != kind) continue;
        if (listed == kMaxPerKind) {
          ++more;
          more_s += e.t1_s - e.t0_s;
          continue;
        }
        ++listed;
        const bool outside = e.t0_s > t.max || e.t1_s < t.min;
        md << "| " << label << " | " << md_cell(kind) << (outside ? " (outside the run)" : "")
           << " | " << seconds(e.t0_s) << " | " << seconds(e.t1_s) << " |\n";
      }
      if (more > 0) {
        md << "| " << label << " | " << md_cell(kind) << " | " << more << " more, "
           << seconds(more_s) << " s in all | |\n";
      }
    }
  }
}

}  // namespace

std::string report_text(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs,
                        const std::vector<Figure>& figs, const std::string& title) {
  std::ostringstream md;
  md << "# " << md_cell(title) << "\n\n";
  bool any_note = false;
  for (const RunInput& run : runs) any_note = any_note || !run.notes.empty();
  if (any_note) {
    md << "## Warnings\n\n";
    for (std::size_t r = 0; r < runs.size(); ++r)
      for (const std::string& note : runs[r].notes)
        md << "- **" << md_cell(run_label(runs[r], r)) << "**: " << md_cell(note) << "\n";
    md << "\n";
  }
  md << "## Metrics\n\n";

  metrics_table(md, runs);
  event_table(md, runs, trs);

  md << "\n## Figures\n";
  for (const Figure& fig : figs) {
    md << "\n### " << fig.caption << "\n\n![" << fig.caption << "](" << fig.file << ")\n";
    if (!fig.note.empty()) md << "\n" << md_cell(fig.note) << "\n";
  }

  md << "\n## Runs\n\nEach run's colour in the figures, and the folder it was read from.\n\n"
     << "| run | colour | law | directory | DOF | samples | t [s] |\n"
     << "|---|---|---|---|---|---|---|\n";
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const ColumnStats& t = trs[r].stats_of("t");
    const std::string& dir = runs[r].source_dir.empty() ? runs[r].run_dir : runs[r].source_dir;
    const std::string law = runs[r].controller.empty() ? "-" : md_cell(runs[r].controller);
    const std::string dash =
        run_dash(r) == 1 ? "" : " (dash type " + std::to_string(run_dash(r)) + ")";
    md << "| " << md_cell(run_label(runs[r], r)) << " | `" << run_color(r) << "`" << dash << " | "
       << law << " | `" << md_cell(dir) << "` | " << trs[r].dof << " | " << trs[r].rows << " | "
       << gp_number(t.min) << " to " << gp_number(t.max) << " |\n";
  }
  md << "\nThe figures were drawn by gnuplot from `" << kScriptFile
     << "`; edit it and run `gnuplot " << kScriptFile << "` in this directory to redraw.\n";
  return md.str();
}

}  // namespace teleop::report::detail
