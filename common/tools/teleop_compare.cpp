// teleop-compare: how far one run's errors are from another's (a networked run against its
// offline replay): max and RMS of the e_m, e_s differences, row by row of trajectory.csv.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "teleop/cli/cli.hpp"
#include "teleop/core/csv.hpp"
#include "teleop/core/json_writer.hpp"
#include "teleop/core/log.hpp"

namespace {

constexpr const char* kProg = "teleop-compare";

// The position-error columns: em_j, es_j (and e_m_j, e_s_j, the glossary's names).
bool is_error_column(const std::string& n) {
  for (const char* prefix : {"em_", "es_", "e_m_", "e_s_"})
    if (n.rfind(prefix, 0) == 0) return true;
  return false;
}

struct Args {
  std::string a_dir, b_dir;
  double from_s = 0.0;
  std::string json_path;            // --json: the JSON into this file, the sentence on stdout
  std::vector<std::string> labels;  // --label A --label B: the runs' names in the sentence
};

// An angle for people: mrad below 0.1 rad, else rad, 2 significant digits at least.
std::string angle(double rad) {
  char b[40];
  if (std::abs(rad) < 0.1)
    std::snprintf(b, sizeof b, "%.2g mrad", rad * 1e3);
  else
    std::snprintf(b, sizeof b, "%.2g rad", rad);
  return b;
}

// The comparison in words: "replay differs from the networked run by 1.2 % of the RMS error (RMS
// difference 1.4 mrad against an RMS error of 0.12 rad; max 0.15 rad; 3000 rows from t = 0 s)".
std::string sentence(const std::string& a, const std::string& b, std::size_t rows, double from_s,
                     double max_diff, double rms_diff, double rms_a) {
  char head[160], tail[240];
  if (rms_a > 0)
    std::snprintf(head, sizeof head, "by %.1f %% of the RMS error", 100.0 * rms_diff / rms_a);
  else
    std::snprintf(head, sizeof head, "by %s RMS (the RMS error is 0)", angle(rms_diff).c_str());
  std::snprintf(tail, sizeof tail,
                " (RMS difference %s against an RMS error of %s; max %s; %zu rows from t = %g s)",
                angle(rms_diff).c_str(), angle(rms_a).c_str(), angle(max_diff).c_str(), rows,
                from_s);
  return b + " differs from " + a + " " + head + tail;
}

int compare(const Args& args) {
  if (args.labels.size() > 2) {
    teleop::log::error(kProg, "--label given %zu times for 2 runs", args.labels.size());
    return 2;
  }
  const teleop::csv::Table a = teleop::csv::read(args.a_dir + "/trajectory.csv");
  const teleop::csv::Table b = teleop::csv::read(args.b_dir + "/trajectory.csv");
  std::vector<size_t> cols;
  for (size_t c = 0; c < a.header.size(); ++c)
    if (is_error_column(a.header[c])) cols.push_back(c);
  if (cols.empty() || a.header != b.header) {
    teleop::log::error(kProg, "the two trajectory.csv files have different columns");
    return 2;
  }
  const size_t n = std::min(a.rows.size(), b.rows.size());
  double max_diff = 0.0, sum_sq_diff = 0.0, sum_sq_a = 0.0;
  size_t count = 0;
  for (size_t r = 0; r < n; ++r) {
    if (a.rows[r][0] < args.from_s) continue;
    for (size_t c : cols) {
      const double d = a.rows[r][c] - b.rows[r][c];
      max_diff = std::max(max_diff, std::abs(d));
      sum_sq_diff += d * d;
      sum_sq_a += a.rows[r][c] * a.rows[r][c];
      ++count;
    }
  }
  const double rms_diff = count ? std::sqrt(sum_sq_diff / static_cast<double>(count)) : 0.0;
  const double rms_a = count ? std::sqrt(sum_sq_a / static_cast<double>(count)) : 0.0;
  teleop::json::Object out;
  out.uinteger("rows", n)
      .num("from_s", args.from_s)
      .num("max_diff_rad", max_diff)
      .num("rms_diff_rad", rms_diff)
      .num("rms_error_rad", rms_a)
      .num("rms_diff_over_rms_error", rms_a > 0 ? rms_diff / rms_a : 0.0);
  if (args.json_path.empty()) {
    std::printf("%s\n", out.text().c_str());
    return 0;
  }
  std::ofstream f(args.json_path);
  f << out.text() << "\n";
  if (!f.flush()) {
    teleop::log::error(kProg, "%s: cannot write", args.json_path.c_str());
    return 1;
  }
  auto name = [&](std::size_t i, const std::string& dir) {
    if (i < args.labels.size()) return args.labels[i];
    std::filesystem::path p = std::filesystem::path(dir).lexically_normal();
    if (!p.has_filename()) p = p.parent_path();
    return p.filename().string();
  };
  std::printf("%s\n", sentence(name(0, args.a_dir), name(1, args.b_dir), n, args.from_s, max_diff,
                               rms_diff, rms_a)
                          .c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "teleop-compare: compares the position errors of two runs (trajectory.csv in each\n"
      "directory, e.g. teleop-report outputs) row by row and prints JSON: the max and RMS\n"
      "of the differences of em_*, es_*, and the RMS error of the first run (with --json FILE:\n"
      "the JSON into FILE, and the same in words on stdout)."};
  Args args;
  app.add_option("RUN_A", args.a_dir,
                 "directory with trajectory.csv (the reference, e.g. networked)")
      ->required();
  app.add_option("RUN_B", args.b_dir, "directory with trajectory.csv (e.g. the offline replay)")
      ->required();
  app.add_option("--from", args.from_s, "compare rows with t >= this [s]");
  app.add_option("--json", args.json_path,
                 "write the JSON into FILE instead, and print the comparison in words: \"replay\n"
                 "differs from networked by 1.2 % of the RMS error (...)\"")
      ->type_name("FILE");
  app.add_option("--label", args.labels,
                 "with --json: the runs' names in the sentence, RUN_A's then RUN_B's (default:\n"
                 "their folders' names)");
  if (const std::optional<int> code = teleop::cli::parse(app, argc, argv)) return *code;
  return teleop::cli::run(
      kProg, [&] { return compare(args); }, teleop::cli::ConfigErrors::kFailure);
}
