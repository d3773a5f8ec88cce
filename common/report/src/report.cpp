// Reads runs' trajectory.csv by header name, writes a gnuplot script, runs it, writes report.md.
#include "teleop/report/report.hpp"

#include "teleop/core/json.hpp"

#include <fcntl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <unordered_map>

namespace teleop::report {
namespace {

namespace fs = std::filesystem;

constexpr const char* kTrajectoryFile = "trajectory.csv";
constexpr const char* kScriptFile = "plots.gp";
constexpr const char* kReportFile = "report.md";

// Pixel size of one panel; a figure is (columns x rows) panels plus the page title.
constexpr int kPanelWidthPx = 720;
constexpr int kPanelHeightPx = 320;
constexpr int kPageTitlePx = 40;

// The page title's font (pt), the panel titles' (the terminal's), and the pixels per point of
// pngcairo (96 dpi); one more title line takes kTitleLinePx.
constexpr double kPageTitlePt = 13.0;
constexpr double kPanelTitlePt = 10.0;
constexpr double kPxPerPt = 96.0 / 72.0;
constexpr int kTitleLinePx = 22;
constexpr int kTitleMarginPx = 24;  // kept clear at each end of a title line

// Advance widths of DejaVu Sans (fontconfig's "Sans" on Debian) for ASCII 32..126, in 1/2048 em
// (its hmtx table). Measured against pngcairo: a 30.1 em title at 13 pt is 528 px of ink.
constexpr int kSansAdvance[95] = {
    651,  821,  942,  1716, 1303, 1946, 1597, 563,  799,  799,  1024, 1716, 651,  739,  651,  690,
    1303, 1303, 1303, 1303, 1303, 1303, 1303, 1303, 1303, 1303, 690,  690,  1716, 1716, 1716, 1087,
    2048, 1401, 1405, 1430, 1577, 1294, 1178, 1587, 1540, 604,  604,  1343, 1141, 1767, 1532, 1612,
    1235, 1612, 1423, 1300, 1251, 1499, 1401, 2025, 1403, 1251, 1403, 799,  690,  799,  1716, 1024,
    1024, 1255, 1300, 1126, 1300, 1260, 721,  1300, 1298, 569,  569,  1186, 569,  1995, 1298, 1253,
    1300, 1300, 842,  1067, 803,  1298, 1212, 1675, 1212, 1212, 1075, 1303, 690,  1303, 1716};

// Width in pixels of `s` (plain text, UTF-8) in DejaVu Sans at `pt` points, rounded up; a
// character beyond ASCII counts as one em (wider than any ASCII glyph but '@').
int text_width_px(const std::string& s, double pt) {
  double em = 0.0;
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 32 && c < 127) {
      em += kSansAdvance[c - 32] / 2048.0;
    } else if (c >= 0xC0) {  // the first byte of a multi-byte character
      em += 1.0;
    }
  }
  return static_cast<int>(std::ceil(em * pt * kPxPerPt));
}

// `text` wrapped at spaces into lines of at most `width_px` at `pt` (a word wider than that
// stays whole on its own line).
std::vector<std::string> wrap_text(const std::string& text, int width_px, double pt) {
  std::vector<std::string> lines;
  std::string line;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find(' ', pos);
    if (end == std::string::npos) end = text.size();
    const std::string word = text.substr(pos, end - pos);
    const std::string joined = line.empty() ? word : line + " " + word;
    if (!line.empty() && text_width_px(joined, pt) > width_px) {
      lines.push_back(line);
      line = word;
    } else {
      line = joined;
    }
    pos = end + 1;
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

// Per-joint colours (Okabe-Ito, readable for colour-blind readers), cycled past the last one.
constexpr const char* kJointColors[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                        "#E69F00", "#56B4E9", "#000000"};

// Per-signal prefixes, each followed by _1.._n in the header. Sm/Ss are part of the contract and
// checked, though no figure draws them.
constexpr const char* kJointPrefixes[] = {"qm", "qs", "dqm", "dqs", "em", "es",
                                          "Sm", "Ss", "Fm",  "Fs",  "Fh", "Fe"};

struct ColumnStats {
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  bool any_nonzero = false;
  bool has_finite() const { return min <= max; }
};

// What the figures need from one trajectory.csv: where each column is and its range.
struct Trajectory {
  std::string csv_path;     // as opened, for messages
  std::string script_path;  // as written into plots.gp (relative to out_dir when possible)
  std::size_t dof = 0;      // n
  std::size_t rows = 0;     // data rows read
  std::unordered_map<std::string, std::size_t> index;  // header name -> 0-based column
  std::vector<ColumnStats> stats;                      // per header column; required ones filled

  std::size_t column(const std::string& name) const { return index.at(name); }
  const ColumnStats& stats_of(const std::string& name) const { return stats[column(name)]; }
};

std::string joint_column(const std::string& prefix, std::size_t j) {
  return prefix + "_" + std::to_string(j);
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

// Splits one CSV line on ',' (the project's CSVs have no quoted fields) into `out`.
void split_fields(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      out.push_back(trim(line.substr(start)));
      return;
    }
    out.push_back(trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

std::optional<double> parse_number(std::string_view s) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return std::nullopt;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

std::string quoted_list(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) {
    if (!out.empty()) out += ", ";
    out += "'" + n + "'";
  }
  return out;
}

// Path of `target` as plots.gp should name it: relative to out_dir when both resolve, so that a
// results tree can be moved as a whole; absolute otherwise.
std::string path_for_script(const fs::path& target, const fs::path& out_dir) {
  std::error_code ec;
  const fs::path canonical_target = fs::weakly_canonical(target, ec);
  if (ec) return fs::absolute(target).string();
  const fs::path canonical_out = fs::weakly_canonical(out_dir, ec);
  if (ec) return canonical_target.string();
  const fs::path rel = fs::relative(canonical_target, canonical_out, ec);
  if (ec || rel.empty()) return canonical_target.string();
  return rel.string();
}

Trajectory load_trajectory(const RunInput& run, const fs::path& out_dir) {
  const fs::path dir(run.run_dir);
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    throw std::runtime_error("run '" + run.label + "': run directory '" + run.run_dir +
                             "' does not exist");
  }
  if (!fs::is_directory(dir, ec)) {
    throw std::runtime_error("run '" + run.label + "': run directory '" + run.run_dir +
                             "' is not a directory");
  }
  Trajectory tr;
  const fs::path csv = dir / kTrajectoryFile;
  tr.csv_path = csv.string();
  std::ifstream in(csv);
  if (!in) {
    throw std::runtime_error(tr.csv_path + ": cannot open (run '" + run.label +
                             "'; expected the run's trajectory.csv)");
  }

  std::string line;
  if (!std::getline(in, line)) {
    throw std::runtime_error(tr.csv_path + ": empty file, expected a header line");
  }
  std::vector<std::string_view> fields;
  split_fields(line, fields);
  const std::size_t header_size = fields.size();
  for (std::size_t i = 0; i < header_size; ++i) {
    std::string name(fields[i]);
    if (name.size() >= 2 && name.front() == '"' && name.back() == '"') {
      name = name.substr(1, name.size() - 2);
    }
    if (!tr.index.emplace(name, i).second) {
      throw std::runtime_error(tr.csv_path + ": duplicate column '" + name + "' in the header");
    }
  }

  while (tr.index.count(joint_column("qm", tr.dof + 1)) != 0) ++tr.dof;
  std::vector<std::string> required = {"t"};
  if (tr.dof == 0) {
    required.push_back("qm_1");  // reported as missing below, with whatever else is missing
  } else {
    for (const char* prefix : kJointPrefixes) {
      for (std::size_t j = 1; j <= tr.dof; ++j) required.push_back(joint_column(prefix, j));
    }
  }
  required.push_back("dTm");
  required.push_back("dTs");
  std::vector<std::string> missing;
  for (const std::string& name : required) {
    if (tr.index.count(name) == 0) missing.push_back(name);
  }
  if (!missing.empty()) {
    throw std::runtime_error(tr.csv_path + ": missing column" + (missing.size() > 1 ? "s " : " ") +
                             quoted_list(missing) + " in the header (n = " +
                             std::to_string(tr.dof) + " DOF found from qm_1..qm_n)");
  }

  // Optional columns whose ranges the figures need: the safety layer's modes, the transport delays.
  for (const char* name :
       {"mode_m", "mode_s", "dTm_transport", "dTs_transport", "dTm_est", "dTs_est"}) {
    if (tr.index.count(name) != 0) required.push_back(name);
  }
  std::vector<std::size_t> used;
  used.reserve(required.size());
  for (const std::string& name : required) used.push_back(tr.index.at(name));
  tr.stats.assign(header_size, ColumnStats{});

  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    split_fields(line, fields);
    if (fields.size() != header_size) {
      throw std::runtime_error(tr.csv_path + ":" + std::to_string(line_no) + ": " +
                               std::to_string(fields.size()) + " fields, the header has " +
                               std::to_string(header_size));
    }
    for (std::size_t k = 0; k < used.size(); ++k) {
      const std::size_t c = used[k];
      const std::optional<double> v = parse_number(fields[c]);
      if (!v) {
        throw std::runtime_error(tr.csv_path + ":" + std::to_string(line_no) + ": column '" +
                                 required[k] + "' = '" + std::string(fields[c]) +
                                 "' is not a number");
      }
      if (std::isfinite(*v)) {
        ColumnStats& s = tr.stats[c];
        s.min = std::min(s.min, *v);
        s.max = std::max(s.max, *v);
        if (*v != 0.0) s.any_nonzero = true;
      }
    }
    ++tr.rows;
  }
  if (in.bad()) throw std::runtime_error(tr.csv_path + ": read error");
  if (tr.rows == 0) throw std::runtime_error(tr.csv_path + ": no data rows after the header");
  if (!tr.stats_of("t").has_finite()) {
    throw std::runtime_error(tr.csv_path + ": column 't' has no finite value");
  }
  tr.script_path = path_for_script(csv, out_dir);
  return tr;
}

// ---- figure description -------------------------------------------------------------------

struct Curve {
  std::string column;  // header name
  std::string legend;  // gnuplot enhanced text
  std::string style;   // gnuplot line style options
  bool abs = false;    // draw |value|
};

struct Panel {
  bool present = false;  // false: an empty cell (this run has fewer joints)
  std::string title;     // plain text
  std::vector<Curve> curves;
};

struct Row {
  std::string ylabel;         // gnuplot enhanced text, with unit
  std::vector<Panel> panels;  // one per run
  bool log_y = false;         // a log-scale y axis (curves drawn as |value|)
};

struct Figure {
  std::string file;
  std::string caption;  // plain text, for the page title and report.md
  std::vector<Row> rows;
};

std::string joint_color(std::size_t j) {
  constexpr std::size_t kCount = sizeof kJointColors / sizeof kJointColors[0];
  return kJointColors[(j - 1) % kCount];
}

std::string solid(std::size_t j) { return "lw 1.5 lc rgb '" + joint_color(j) + "'"; }
std::string dashed(std::size_t j) { return "lw 1 dt 2 lc rgb '" + joint_color(j) + "'"; }

std::string run_label(const RunInput& run, std::size_t i) {
  return run.label.empty() ? "run " + std::to_string(i + 1) : run.label;
}

// One row per side; in each panel `prefix_side_j` for every joint, legend `sym_{side,j}`.
Figure per_side_figure(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs,
                       std::string file, std::string caption, const std::string& prefix,
                       const std::string& sym, const std::string& unit) {
  Figure fig{std::move(file), std::move(caption), {}};
  for (const char side : {'m', 's'}) {
    Row row;
    row.ylabel = sym + "_" + side + " [" + unit + "]";
    for (std::size_t r = 0; r < runs.size(); ++r) {
      Panel p;
      p.present = true;
      p.title = run_label(runs[r], r) + ": " + (side == 'm' ? "master" : "slave");
      for (std::size_t j = 1; j <= trs[r].dof; ++j) {
        p.curves.push_back({joint_column(prefix + side, j),
                            sym + "_{" + side + "," + std::to_string(j) + "}", solid(j)});
      }
      row.panels.push_back(std::move(p));
    }
    fig.rows.push_back(std::move(row));
  }
  return fig;
}

// |e| of every joint on a log scale, one row per side: the late errors (a few mrad) stay visible
// beside the first seconds' (tenths of a rad), and two runs' late levels compare at a glance.
Figure error_log_figure(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs) {
  Figure fig = per_side_figure(runs, trs, "error_log.png",
                               "Position errors |e_m|, |e_s|, log scale (dotted: the late window's "
                               "start; dashed: the settling tolerance)",
                               "e", "e", "rad");
  for (Row& row : fig.rows) {
    row.log_y = true;
    row.ylabel = "|" + row.ylabel.substr(0, row.ylabel.find(' ')) + "| [rad]";
    for (Panel& p : row.panels) {
      for (Curve& c : p.curves) {
        c.abs = true;
        c.legend = "|" + c.legend + "|";
      }
    }
  }
  return fig;
}

Figure torques_figure(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs) {
  Figure fig{"torques.png", "Control torques F_m, F_s (dashed: operator F_h, environment F_e)", {}};
  for (const char side : {'m', 's'}) {
    // The external torque acting on this side: the operator's on the master, the environment's
    // on the slave. Drawn in every panel of the row when any run has it non-zero, so that the
    // panels stay comparable.
    const std::string ext = side == 'm' ? "Fh" : "Fe";
    const std::string ext_sym = side == 'm' ? "F_{h," : "F_{e,";
    bool draw_ext = false;
    for (const Trajectory& tr : trs) {
      for (std::size_t j = 1; j <= tr.dof; ++j) {
        if (tr.stats_of(joint_column(ext, j)).any_nonzero) draw_ext = true;
      }
    }
    Row row;
    row.ylabel = std::string("torque, ") + (side == 'm' ? "master" : "slave") + " [N m]";
    for (std::size_t r = 0; r < runs.size(); ++r) {
      Panel p;
      p.present = true;
      p.title = run_label(runs[r], r) + ": " + (side == 'm' ? "master" : "slave");
      for (std::size_t j = 1; j <= trs[r].dof; ++j) {
        const std::string js = std::to_string(j);
        p.curves.push_back({joint_column(std::string("F") + side, j),
                            std::string("F_{") + side + "," + js + "}", solid(j)});
        if (draw_ext) p.curves.push_back({joint_column(ext, j), ext_sym + js + "}", dashed(j)});
      }
      row.panels.push_back(std::move(p));
    }
    fig.rows.push_back(std::move(row));
  }
  return fig;
}

Figure tracking_figure(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs) {
  Figure fig{"tracking.png", "Position tracking q_m (blue, solid) vs q_s (red, dotted)", {}};
  std::size_t max_dof = 0;
  for (const Trajectory& tr : trs) max_dof = std::max(max_dof, tr.dof);
  for (std::size_t j = 1; j <= max_dof; ++j) {
    const std::string js = std::to_string(j);
    Row row;
    row.ylabel = "q_" + js + " [rad]";
    for (std::size_t r = 0; r < runs.size(); ++r) {
      Panel p;
      p.present = j <= trs[r].dof;
      p.title = run_label(runs[r], r) + ": joint " + js;
      if (p.present) {
        p.curves.push_back({joint_column("qm", j), "q_{m," + js + "}", "lw 2 lc rgb '#0000FF'"});
        p.curves.push_back(
            {joint_column("qs", j), "q_{s," + js + "}", "lw 2 dt 3 lc rgb '#FF0000'"});
      }
      row.panels.push_back(std::move(p));
    }
    fig.rows.push_back(std::move(row));
  }
  return fig;
}

// One row, one panel per run with the same curves in each.
Figure one_row_figure(const std::vector<RunInput>& runs, std::string file, std::string caption,
                      const std::string& ylabel, const std::string& panel_title,
                      const std::vector<Curve>& curves) {
  Figure fig{std::move(file), std::move(caption), {}};
  Row row;
  row.ylabel = ylabel;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    Panel p;
    p.present = true;
    p.title = run_label(runs[r], r) + ": " + panel_title;
    p.curves = curves;
    row.panels.push_back(std::move(p));
  }
  fig.rows.push_back(std::move(row));
  return fig;
}

// The two delays of the sample in use, never under one name: its age at use (t - t_send, the
// paper's dT(t), solid) and its transport delay (t_recv - t_send, thin dashed; optional columns,
// drawn when every run has them). Under the paper channel they coincide. Both are nan before the
// first sample, so the plot stays empty there.
// A run whose delays hold no number at all has no ground truth (under DDS-Security's full
// protection the shim cannot read the samples): its panel draws the receivers' estimates dT_est
// (optional columns dTm_est, dTs_est) instead, and the caption says why.
Figure delays_figure(const std::vector<RunInput>& runs, const std::vector<Trajectory>& trs,
                     bool with_transport) {
  std::vector<Curve> curves = {
      {"dTm", "dT_m forward, age at use", "lw 1.5 lc rgb '#0072B2'"},
      {"dTs", "dT_s backward, age at use", "lw 1.5 lc rgb '#D55E00'"}};
  if (with_transport) {
    curves.push_back({"dTm_transport", "forward, transport delay", "lw 1 dt 2 lc rgb '#56B4E9'"});
    curves.push_back({"dTs_transport", "backward, transport delay", "lw 1 dt 2 lc rgb '#E69F00'"});
  }
  const std::vector<Curve> estimates = {
      {"dTm_est", "forward, estimate dT_{est}", "lw 1.5 lc rgb '#0072B2'"},
      {"dTs_est", "backward, estimate dT_{est}", "lw 1.5 lc rgb '#D55E00'"}};
  Figure fig = one_row_figure(runs, "delays.png", "Delays: age at use (solid), transport (dashed)",
                              "delay [s]", "delays", curves);
  std::string missing;
  bool estimated = false;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    Panel& p = fig.rows[0].panels[r];
    std::vector<Curve> kept;
    for (const Curve& c : p.curves)
      if (trs[r].stats_of(c.column).has_finite()) kept.push_back(c);
    if (kept.size() < p.curves.size()) missing += (missing.empty() ? "" : ", ") + run_label(runs[r], r);
    if (kept.empty()) {
      for (const Curve& c : estimates) {
        if (trs[r].index.count(c.column) != 0 && trs[r].stats_of(c.column).has_finite()) {
          kept.push_back(c);
          estimated = true;
        }
      }
      if (!kept.empty()) p.title = run_label(runs[r], r) + ": delays, estimated";
    }
    p.curves = kept;
    p.present = !kept.empty();
  }
  if (!missing.empty()) {
    fig.caption += " (" + missing +
                   ": no ground truth where the shim could not read the samples, as under "
                   "DDS-Security's full protection" +
                   (estimated ? "; the receivers' estimates dT_est are drawn instead)" : ")");
  }
  return fig;
}

// The safety layer's mode per side, for runs where it ever left plain control.
Figure safety_figure(const std::vector<RunInput>& runs) {
  return one_row_figure(runs, "safety.png", "Safety mode: 0 control, 1 hold, 2 resuming", "mode",
                        "safety mode",
                        {{"mode_m", "master", "lw 2 lc rgb '#0072B2'"},
                         {"mode_s", "slave", "lw 2 dt 2 lc rgb '#D55E00'"}});
}

// ---- gnuplot script -----------------------------------------------------------------------

// A gnuplot single-quoted string: no escapes but '' for a quote; control characters become spaces.
std::string gp_quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) {
    if (c == '\'') {
      out += "''";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "'";
}

// User text for a gnuplot comment: one line, and no backslash (which would continue the line).
std::string gp_comment_text(const std::string& s) {
  std::string out = s;
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == '\\') c = ' ';
  }
  return out;
}

std::string gp_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// [lo, hi] widened by `below` and `above` times the span; a constant signal gets a span of 10 %
// of its value (or 2 when it is 0).
std::pair<double, double> padded(double lo, double hi, double below = 0.05, double above = 0.05) {
  double span = hi - lo;
  const double scale = std::max({1.0, std::fabs(lo), std::fabs(hi)});
  if (span <= 1e-12 * scale) {
    span = hi != 0.0 ? 0.1 * std::fabs(hi) : 2.0;
    lo -= 0.5 * span;
    hi += 0.5 * span;
  }
  return {lo - below * span, hi + above * span};
}

// Head room above the data for the legend, which sits inside the top of each panel.
constexpr double kKeyHeadroom = 0.25;

// A gnuplot double-quoted string whose lines are `lines` (joined by \n); control characters
// become spaces, '"' and '\' are escaped.
std::string gp_lines(const std::vector<std::string>& lines) {
  std::string out = "\"";
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i > 0) out += "\\n";
    for (const char c : lines[i]) {
      if (c == '"' || c == '\\') {
        out += '\\';
        out += c;
      } else if (static_cast<unsigned char>(c) < 0x20) {
        out += ' ';
      } else {
        out += c;
      }
    }
  }
  return out + "\"";
}

// The colour of an event kind: fixed for the scenario's and the safety layer's windows, else
// cycled.
std::string event_color(const std::string& kind, std::size_t index) {
  const std::pair<const char*, const char*> fixed[] = {
      {"operator", "#E69F00"}, {"contact (non-passive)", "#56B4E9"}, {"contact", "#009E73"},
      {"outage", "#555555"},   {"hold, slave", "#882255"},           {"hold", "#CC79A7"}};
  for (const auto& [prefix, color] : fixed)
    if (kind.rfind(prefix, 0) == 0) return color;
  constexpr const char* kOthers[] = {"#F0E442", "#0072B2", "#D55E00"};
  return kOthers[index % 3];
}

constexpr const char* kBandFill = "fillstyle transparent solid 0.15 noborder";
constexpr const char* kStripFill = "fillstyle transparent solid 0.6 noborder";

// The page title's lines and the canvas width: at least a panel per column, wider only when a
// single word of the title would not fit; title, then the caption, each wrapped to the width.
std::pair<std::vector<std::string>, int> page_title(const std::string& title,
                                                    const std::string& caption, int min_width) {
  int width = min_width;
  for (const std::string& text : {title, caption}) {
    std::size_t pos = 0;
    while (pos <= text.size()) {
      std::size_t end = text.find(' ', pos);
      if (end == std::string::npos) end = text.size();
      width = std::max(
          width, text_width_px(text.substr(pos, end - pos), kPageTitlePt) + 2 * kTitleMarginPx);
      pos = end + 1;
    }
  }
  const int room = width - 2 * kTitleMarginPx;
  std::vector<std::string> lines;
  if (text_width_px(title + ": " + caption, kPageTitlePt) <= room) {
    lines.push_back(title + ": " + caption);
  } else {
    for (const std::string& text : {title, caption})
      for (std::string& l : wrap_text(text, room, kPageTitlePt)) lines.push_back(std::move(l));
  }
  return {lines, width};
}

void write_figure(std::ostream& gp, const Figure& fig, const std::vector<RunInput>& runs,
                  const std::vector<Trajectory>& trs, const std::string& title,
                  std::pair<double, double> t_range) {
  const std::size_t n_rows = fig.rows.size();
  const std::size_t n_cols = trs.size();
  // A panel wide enough for its title, too.
  int panel_width = kPanelWidthPx;
  for (const Row& row : fig.rows)
    for (const Panel& p : row.panels)
      panel_width =
          std::max(panel_width, text_width_px(p.title, kPanelTitlePt) + 2 * kTitleMarginPx);
  const auto [title_lines, width] =
      page_title(title, fig.caption, panel_width * static_cast<int>(n_cols));
  const int height = kPanelHeightPx * static_cast<int>(n_rows) + kPageTitlePx +
                     kTitleLinePx * static_cast<int>(title_lines.size() - 1);
  gp << "\n# ---- " << fig.file << ": " << gp_comment_text(fig.caption) << "\n";
  gp << "set terminal @term size " << width << "," << height << "\n";
  gp << "set output " << gp_quote(fig.file) << "\n";
  gp << "set multiplot layout " << n_rows << "," << n_cols << " rowsfirst title "
     << gp_lines(title_lines) << " noenhanced font '," << gp_number(kPageTitlePt) << "'\n";
  gp << "set xrange [" << gp_number(t_range.first) << ":" << gp_number(t_range.second) << "]\n";
  for (const Row& row : fig.rows) {
    // One y range per row across runs, so that the panels compare at a glance.
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    for (std::size_t r = 0; r < n_cols; ++r) {
      if (!row.panels[r].present) continue;
      for (const Curve& c : row.panels[r].curves) {
        const ColumnStats& s = trs[r].stats_of(c.column);
        if (!s.has_finite()) continue;
        if (c.abs) {
          hi = std::max(hi, std::max(std::fabs(s.min), std::fabs(s.max)));
          lo = 0.0;
        } else {
          lo = std::min(lo, s.min);
          hi = std::max(hi, s.max);
        }
      }
    }
    if (row.log_y) {
      // Four decades below the largest |value|, one above it for the legend.
      gp << "set logscale y\nset format y '10^{%T}'\n";
      if (hi > 0.0) {
        gp << "set yrange [" << gp_number(hi * 1e-4) << ":" << gp_number(hi * 10.0) << "]\n";
      } else {
        gp << "set autoscale y\n";
      }
    } else if (lo <= hi) {
      const auto [y0, y1] = padded(lo, hi, 0.05, kKeyHeadroom);
      gp << "set yrange [" << gp_number(y0) << ":" << gp_number(y1) << "]\n";
    } else {
      gp << "set autoscale y\n";
    }
    gp << "set ylabel " << gp_quote(row.ylabel) << "\n";
    for (std::size_t r = 0; r < n_cols; ++r) {
      const Panel& p = row.panels[r];
      if (!p.present) {
        gp << "set multiplot next\n";
        continue;
      }
      gp << "set title " << gp_quote(p.title) << " noenhanced\n";
      // The run's event windows, behind the curves; one legend entry per kind.
      std::vector<std::string> kinds;
      std::vector<bool> strips;
      for (const EventWindow& e : runs[r].events) {
        const double t0 = std::max(e.t0_s, t_range.first);
        const double t1 = std::min(e.t1_s, t_range.second);
        if (!(t0 <= t1)) continue;
        if (std::find(kinds.begin(), kinds.end(), e.kind) == kinds.end()) {
          kinds.push_back(e.kind);
          strips.push_back(e.strip);
        }
        const std::size_t k =
            static_cast<std::size_t>(std::find(kinds.begin(), kinds.end(), e.kind) - kinds.begin());
        gp << "set object rect from first " << gp_number(t0) << ", graph 0 to first "
           << gp_number(t1) << (e.strip ? ", graph 0.06 front" : ", graph 1 behind")
           << " fillcolor rgb '" << event_color(e.kind, k) << "' "
           << (e.strip ? kStripFill : kBandFill) << "\n";
      }
      if (row.log_y) {  // the late window's start and the settling tolerance
        if (std::isfinite(runs[r].late_from_s)) {
          gp << "set arrow from first " << gp_number(runs[r].late_from_s) << ", graph 0 to first "
             << gp_number(runs[r].late_from_s) << ", graph 1 nohead dt 3 lw 1.5 lc rgb '#444444'\n";
        }
        if (std::isfinite(runs[r].settle_tol_rad) && runs[r].settle_tol_rad > 0.0) {
          gp << "set arrow from graph 0, first " << gp_number(runs[r].settle_tol_rad)
             << " to graph 1, first " << gp_number(runs[r].settle_tol_rad)
             << " nohead dt 2 lw 1.5 lc rgb '#444444'\n";
        }
      }
      const std::string file_var = "f" + std::to_string(r + 1);
      const std::string t_col = std::to_string(trs[r].column("t") + 1);
      gp << "plot ";
      for (std::size_t k = 0; k < p.curves.size(); ++k) {
        const Curve& c = p.curves[k];
        const std::string y_col = std::to_string(trs[r].column(c.column) + 1);
        if (k > 0) gp << ", \\\n     ";
        gp << file_var << " skip 1 using " << t_col << ":"
           << (c.abs ? "(abs($" + y_col + "))" : y_col) << " with lines " << c.style << " title "
           << gp_quote(c.legend);
      }
      for (std::size_t k = 0; k < kinds.size(); ++k) {
        gp << ", \\\n     keyentry with boxes fillcolor rgb '" << event_color(kinds[k], k) << "' "
           << (strips[k] ? kStripFill : kBandFill) << " title " << gp_quote(kinds[k]);
      }
      gp << "\nunset object\nunset arrow\n";
    }
    if (row.log_y) gp << "unset logscale y\nset format y '% h'\n";
  }
  gp << "unset multiplot\nset output\n";
}

std::string script_text(const std::vector<Figure>& figs, const std::vector<RunInput>& runs,
                        const std::vector<Trajectory>& trs, const std::string& title) {
  double t0 = std::numeric_limits<double>::infinity();
  double t1 = -t0;
  for (const Trajectory& tr : trs) {
    t0 = std::min(t0, tr.stats_of("t").min);
    t1 = std::max(t1, tr.stats_of("t").max);
  }
  const std::pair<double, double> t_range =
      t1 > t0 ? std::make_pair(t0, t1) : padded(t0, t1, 0.0, 0.0);

  std::ostringstream gp;
  gp << "# plots.gp: figures for \"" << gp_comment_text(title) << "\", written by teleop-report.\n"
     << "# Run from this directory to redraw after editing: gnuplot plots.gp\n"
     << "# Data: one trajectory.csv per run (header line skipped; columns by number, found from"
     << " the header).\n\n";
  gp << "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
     << "  term = \"pngcairo enhanced font 'Sans,10'\"\n"
     << "} else {\n"
     << "  term = 'png enhanced'\n"
     << "}\n";
  gp << "set datafile separator ','\n"
     << "set grid\n"
     << "set key top right horizontal opaque box samplen 2 font ',9'\n"
     << "set xlabel 't [s]'\n"
     << "set lmargin 10\n";
  for (std::size_t r = 0; r < trs.size(); ++r) {
    gp << "f" << r + 1 << " = " << gp_quote(trs[r].script_path) << "  # "
       << gp_comment_text(run_label(runs[r], r)) << "\n";
  }
  for (const Figure& fig : figs) write_figure(gp, fig, runs, trs, title, t_range);
  return gp.str();
}

// ---- running gnuplot ----------------------------------------------------------------------

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

// Runs `gnuplot <script>` with `dir` as its working directory, stdin and stdout on /dev/null, and
// stderr captured. Throws when it cannot start or exits non-zero.
void run_gnuplot(const fs::path& dir, const std::string& script) {
  const std::string dir_s = dir.string();
  int err_pipe[2] = {-1, -1};   // gnuplot's stderr
  int exec_pipe[2] = {-1, -1};  // child -> parent: errno when chdir/exec failed
  if (::pipe2(err_pipe, O_CLOEXEC) != 0 || ::pipe2(exec_pipe, O_CLOEXEC) != 0) {
    const std::string why = std::strerror(errno);
    close_fd(err_pipe[0]);
    close_fd(err_pipe[1]);
    throw std::runtime_error("cannot run gnuplot: pipe: " + why);
  }
  int dev_null = ::open("/dev/null", O_RDWR | O_CLOEXEC);
  // Everything the child touches is prepared before fork: it only calls async-signal-safe code.
  std::string prog = "gnuplot";
  std::string arg = script;
  char* const argv[] = {prog.data(), arg.data(), nullptr};

  const pid_t pid = ::fork();
  if (pid < 0) {
    const std::string why = std::strerror(errno);
    for (int* fd : {&err_pipe[0], &err_pipe[1], &exec_pipe[0], &exec_pipe[1], &dev_null}) {
      close_fd(*fd);
    }
    throw std::runtime_error("cannot run gnuplot: fork: " + why);
  }
  if (pid == 0) {
    int stage = 0;  // 0: chdir, 1: exec
    if (::chdir(dir_s.c_str()) == 0) {
      if (dev_null >= 0) {
        ::dup2(dev_null, STDIN_FILENO);
        ::dup2(dev_null, STDOUT_FILENO);
      }
      ::dup2(err_pipe[1], STDERR_FILENO);
      stage = 1;
      ::execvp(argv[0], argv);
    }
    const int report[2] = {stage, errno};
    ssize_t ignored = ::write(exec_pipe[1], report, sizeof report);
    (void)ignored;
    ::_exit(127);
  }

  close_fd(err_pipe[1]);
  close_fd(exec_pipe[1]);
  close_fd(dev_null);

  int report[2] = {0, 0};
  ssize_t got = 0;
  do {
    got = ::read(exec_pipe[0], report, sizeof report);
  } while (got < 0 && errno == EINTR);
  close_fd(exec_pipe[0]);

  // Read stderr to EOF before waiting, so that a chatty gnuplot cannot block on a full pipe.
  std::string err_text;
  char buf[4096];
  while (true) {
    const ssize_t n = ::read(err_pipe[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    err_text.append(buf, static_cast<std::size_t>(n));
  }
  close_fd(err_pipe[0]);

  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }

  if (got == static_cast<ssize_t>(sizeof report)) {
    const std::string why = std::strerror(report[1]);
    if (report[0] == 0) {
      throw std::runtime_error("cannot run gnuplot: chdir to '" + dir_s + "': " + why);
    }
    throw std::runtime_error("cannot run gnuplot: " + why +
                             " (is gnuplot installed and on PATH? Debian: apt-get install "
                             "gnuplot-nox)");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string how = WIFEXITED(status)
                                ? "exit status " + std::to_string(WEXITSTATUS(status))
                                : "killed by signal " + std::to_string(WTERMSIG(status));
    constexpr std::size_t kMaxQuoted = 2000;
    if (err_text.size() > kMaxQuoted)
      err_text = "..." + err_text.substr(err_text.size() - kMaxQuoted);
    while (!err_text.empty() && (err_text.back() == '\n' || err_text.back() == ' ')) {
      err_text.pop_back();
    }
    throw std::runtime_error("gnuplot failed on " + (dir / script).string() + " (" + how +
                             "): " + (err_text.empty() ? "no message" : err_text));
  }
}

// ---- report.md ----------------------------------------------------------------------------

// A metric's JSON text for people: numbers to 4 significant digits (metrics.json keeps them
// all), strings without their quotes, null as n/a, an object as "key value, ...".
std::string human(const std::string& json_text) {
  auto fmt = [](const json::Json& j) -> std::string {
    switch (j.type) {
      case json::Json::Type::kNumber: {
        // Whole numbers and anything from 1000 up as integers; the rest to 4 significant digits.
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
  };
  try {
    const json::Json j = json::JsonParser(json_text).parse();
    if (j.type != json::Json::Type::kObject) return fmt(j);
    std::string out;
    auto add = [&](const std::string& k, const json::Json& v) {
      out += (out.empty() ? "" : ", ") + k + " " + fmt(v);
    };
    for (const char* k : {"p50", "p99", "max"})  // percentiles in their natural order
      if (j.has(k)) add(k, j[k]);
    for (const auto& [k, v] : j.object)
      if (k != "p50" && k != "p99" && k != "max") add(k, v);
    return out;
  } catch (const std::exception&) {
    return json_text;  // not JSON: shown as given
  }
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

  std::vector<std::string> keys;
  for (const RunInput& run : runs) {
    for (const auto& kv : run.metrics) {
      if (std::find(keys.begin(), keys.end(), kv.first) == keys.end()) keys.push_back(kv.first);
    }
  }
  if (keys.empty()) {
    md << "No metrics were given.\n";
  } else {
    md << "| metric |";
    for (std::size_t r = 0; r < runs.size(); ++r)
      md << " " << md_cell(run_label(runs[r], r)) << " |";
    md << "\n|---|";
    for (std::size_t r = 0; r < runs.size(); ++r) md << "---|";
    md << "\n";
    for (const std::string& key : keys) {
      md << "| " << md_cell(key) << " |";
      for (const RunInput& run : runs) {
        const auto it = std::find_if(run.metrics.begin(), run.metrics.end(),
                                     [&key](const auto& kv) { return kv.first == key; });
        md << " " << (it == run.metrics.end() ? std::string("-") : md_cell(human(it->second)))
           << " |";
      }
      md << "\n";
    }
  }

  md << "\n## Figures\n";
  for (const Figure& fig : figs) {
    md << "\n### " << fig.caption << "\n\n![" << fig.caption << "](" << fig.file << ")\n";
  }

  md << "\n## Runs\n\n| run | directory | DOF | samples | t [s] |\n|---|---|---|---|---|\n";
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const ColumnStats& t = trs[r].stats_of("t");
    const std::string& dir = runs[r].source_dir.empty() ? runs[r].run_dir : runs[r].source_dir;
    md << "| " << md_cell(run_label(runs[r], r)) << " | `" << md_cell(dir) << "` | " << trs[r].dof
       << " | " << trs[r].rows << " | " << gp_number(t.min) << " to " << gp_number(t.max) << " |\n";
  }
  md << "\nThe figures were drawn by gnuplot from `" << kScriptFile
     << "`; edit it and run `gnuplot " << kScriptFile << "` in this directory to redraw.\n";
  return md.str();
}

void write_text_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error(path.string() + ": cannot open for writing");
  out << text;
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

}  // namespace

ReportResult write_report(const std::vector<RunInput>& runs, const std::string& out_dir,
                          const std::string& title) {
  if (runs.empty()) throw std::runtime_error("write_report: no runs given");
  const fs::path out(out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) {
    throw std::runtime_error("output directory '" + out_dir + "': cannot create (" +
                             (ec ? ec.message() : std::string("not a directory")) + ")");
  }

  std::vector<Trajectory> trs;
  trs.reserve(runs.size());
  for (const RunInput& run : runs) trs.push_back(load_trajectory(run, out));

  std::vector<Figure> figs;
  figs.push_back(per_side_figure(runs, trs, "position_errors.png", "Position errors e_m, e_s", "e",
                                 "e", "rad"));
  figs.push_back(error_log_figure(runs, trs));
  // Velocity errors (the controller's e-dot) are optional columns dem_*, des_* after dTs.
  bool all_have_de = true;
  for (const Trajectory& tr : trs) all_have_de = all_have_de && tr.index.count("dem_1") != 0;
  if (all_have_de) {
    figs.push_back(per_side_figure(runs, trs, "velocity_errors.png",
                                   "Velocity errors de_m, de_s (as the controllers used them)",
                                   "de", "de", "rad/s"));
  }
  figs.push_back(per_side_figure(runs, trs, "velocities.png", "Joint velocities dq_m, dq_s", "dq",
                                 "dq", "rad/s"));
  figs.push_back(torques_figure(runs, trs));
  figs.push_back(tracking_figure(runs, trs));
  bool all_have_transport = true;
  for (const Trajectory& tr : trs)
    all_have_transport = all_have_transport && tr.index.count("dTm_transport") != 0 &&
                         tr.index.count("dTs_transport") != 0;
  figs.push_back(delays_figure(runs, trs, all_have_transport));
  bool all_have_mode = true, any_hold = false;
  for (const Trajectory& tr : trs) {
    all_have_mode = all_have_mode && tr.index.count("mode_m") != 0 && tr.index.count("mode_s") != 0;
    if (all_have_mode)
      any_hold = any_hold || tr.stats_of("mode_m").any_nonzero || tr.stats_of("mode_s").any_nonzero;
  }
  if (all_have_mode && any_hold) figs.push_back(safety_figure(runs));

  ReportResult result;
  for (const Figure& fig : figs) {
    const fs::path png = out / fig.file;
    fs::remove(png, ec);  // so that a stale figure cannot pass for a new one
    result.figures.push_back(png.string());
  }

  write_text_file(out / kScriptFile, script_text(figs, runs, trs, title));
  run_gnuplot(out, kScriptFile);
  for (const std::string& png : result.figures) {
    if (!fs::exists(png, ec) || fs::file_size(png, ec) == 0 || ec) {
      throw std::runtime_error("gnuplot exited cleanly but did not write " + png);
    }
  }

  const fs::path md = out / kReportFile;
  write_text_file(md, report_text(runs, trs, figs, title));
  result.report_md = md.string();
  return result;
}

}  // namespace teleop::report
