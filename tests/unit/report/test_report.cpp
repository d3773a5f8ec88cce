// Tests of teleop::report::write_report on synthetic trajectory.csv files (needs gnuplot on PATH).
#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/report/report.hpp"

namespace teleop::report {
namespace {

namespace fs = std::filesystem;

const char* const kFigures[] = {"position_errors.png", "error_log.png", "velocities.png",
                                "torques.png",         "tracking.png",  "delays.png"};

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A PNG as pngcairo writes it (8-bit RGB or RGBA, not interlaced), decoded to look at pixels.
struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<unsigned char> px;  // rows top to bottom, `channels` bytes a pixel
  bool dark(int x, int y) const {
    const unsigned char* p = &px[(static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                                  static_cast<std::size_t>(x)) *
                                 static_cast<std::size_t>(channels)];
    return p[0] < 128 && p[1] < 128 && p[2] < 128;
  }
};

Image read_png(const fs::path& path) {
  const std::string b = read_all(path);
  auto be32 = [&](std::size_t at) {
    return (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at])) << 24) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 1])) << 16) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 2])) << 8) |
           static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 3]));
  };
  Image img;
  std::string idat;
  for (std::size_t at = 8; at + 8 <= b.size();) {
    const std::uint32_t len = be32(at);
    const std::string type = b.substr(at + 4, 4);
    if (type == "IHDR") {
      img.width = static_cast<int>(be32(at + 8));
      img.height = static_cast<int>(be32(at + 12));
      if (b[at + 16] != 8 || b[at + 18] != 0 || b[at + 19] != 0 || b[at + 20] != 0)
        throw std::runtime_error(path.string() + ": not an 8-bit non-interlaced PNG");
      img.channels = b[at + 17] == 2 ? 3 : b[at + 17] == 6 ? 4 : 0;
      if (img.channels == 0) throw std::runtime_error(path.string() + ": not RGB or RGBA");
    } else if (type == "IDAT") {
      idat += b.substr(at + 8, len);
    }
    at += 12 + len;
  }
  const std::size_t stride =
      static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.channels);
  std::vector<unsigned char> raw((stride + 1) * static_cast<std::size_t>(img.height));
  uLongf raw_len = static_cast<uLongf>(raw.size());
  if (uncompress(raw.data(), &raw_len, reinterpret_cast<const Bytef*>(idat.data()),
                 static_cast<uLong>(idat.size())) != Z_OK ||
      raw_len != raw.size())
    throw std::runtime_error(path.string() + ": bad image data");
  img.px.assign(stride * static_cast<std::size_t>(img.height), 0);
  const std::size_t bpp = static_cast<std::size_t>(img.channels);
  for (std::size_t y = 0; y < static_cast<std::size_t>(img.height); ++y) {
    const unsigned char filter = raw[y * (stride + 1)];
    const unsigned char* in = &raw[y * (stride + 1) + 1];
    unsigned char* out = &img.px[y * stride];
    const unsigned char* up = y > 0 ? &img.px[(y - 1) * stride] : nullptr;
    for (std::size_t i = 0; i < stride; ++i) {
      const int a = i >= bpp ? out[i - bpp] : 0, u = up ? up[i] : 0,
                c = (i >= bpp && up) ? up[i - bpp] : 0;
      int pred = 0;
      if (filter == 1) pred = a;
      if (filter == 2) pred = u;
      if (filter == 3) pred = (a + u) / 2;
      if (filter == 4) {  // Paeth
        const int p = a + u - c, pa = std::abs(p - a), pb = std::abs(p - u), pc = std::abs(p - c);
        pred = (pa <= pb && pa <= pc) ? a : (pb <= pc ? u : c);
      }
      out[i] = static_cast<unsigned char>(in[i] + pred);
    }
  }
  return img;
}

struct CsvOptions {
  std::size_t dof = 2;
  double duration_s = 3.0;
  bool operator_torque = true;             // Fh non-zero
  std::string drop_column;                 // leave this column out of header and rows
  std::vector<std::string> extra_columns;  // after dTs, e.g. "dTm_est"
  std::function<std::string(std::size_t row, const std::string& column, double value)> field;
};

CsvOptions with_dof(std::size_t dof, double duration_s = 3.0) {
  CsvOptions o;
  o.dof = dof;
  o.duration_s = duration_s;
  return o;
}

// The synthetic value of column `c` at time t: decaying errors, sinusoidal positions and torques,
// the paper's delay profiles without their noise term, Fe zero throughout.
double synthetic_value(const std::string& c, double t, bool operator_torque) {
  if (c == "t") return t;
  if (c == "dTm") return 0.4 + 0.3 * std::sin(2.0 * t);
  if (c == "dTs") return 0.3 + 0.2 * std::sin(3.0 * t);
  if (c == "dTm_est") return 0.41 + 0.3 * std::sin(2.0 * t);
  if (c == "dTs_est") return 0.31 + 0.2 * std::sin(3.0 * t);
  if (c == "delay_fwd") return synthetic_value("dTm", t, operator_torque);  // as under PAPER
  if (c == "delay_bwd") return synthetic_value("dTs", t, operator_torque);
  if (c.rfind("energy_obs_", 0) == 0) return 1.0 - std::exp(-t);  // a TDPA run's energies
  if (c.rfind("energy_diss_", 0) == 0) return 0.1 * t;
  const std::size_t us = c.find('_');
  const std::string p = c.substr(0, us);
  const double j = std::stod(c.substr(us + 1));
  if (p == "qm") return 0.5 * std::sin(t + j);
  if (p == "qs") return 0.5 * std::sin(t - 0.4 + j);
  if (p == "dqm") return 0.5 * std::cos(t + j);
  if (p == "dqs") return 0.5 * std::cos(t - 0.4 + j);
  if (p == "em" || p == "Sm") return 0.3 * std::exp(-t) * std::cos(3.0 * t + j);
  if (p == "es" || p == "Ss") return -0.2 * std::exp(-t) * std::cos(2.0 * t + j);
  if (p == "Fm") return 5.0 * std::sin(4.0 * t + j);
  if (p == "Fs") return 4.0 * std::cos(4.0 * t + j);
  if (p == "Fh") return operator_torque ? 2.0 * std::sin(0.5 * t) : 0.0;
  return 0.0;
}

// Writes dir/trajectory.csv in the project's column order, with synthetic_value() values.
void write_csv(const fs::path& dir, const CsvOptions& o) {
  fs::create_directories(dir);
  std::vector<std::string> cols = {"t"};
  for (const char* prefix :
       {"qm", "qs", "dqm", "dqs", "em", "es", "Sm", "Ss", "Fm", "Fs", "Fh", "Fe"}) {
    for (std::size_t j = 1; j <= o.dof; ++j) cols.push_back(prefix + ("_" + std::to_string(j)));
  }
  cols.push_back("dTm");
  cols.push_back("dTs");
  for (const std::string& c : o.extra_columns) cols.push_back(c);

  std::ofstream out(dir / "trajectory.csv");
  bool first = true;
  for (const std::string& c : cols) {
    if (c == o.drop_column) continue;
    out << (first ? "" : ",") << c;
    first = false;
  }
  out << "\n";
  const auto steps = static_cast<std::size_t>(std::lround(o.duration_s / 0.01));
  for (std::size_t k = 0; k <= steps; ++k) {
    const double t = 0.01 * static_cast<double>(k);
    first = true;
    for (const std::string& c : cols) {
      if (c == o.drop_column) continue;
      const double v = synthetic_value(c, t, o.operator_torque);
      std::ostringstream field;
      field.precision(9);
      field << v;
      out << (first ? "" : ",") << (o.field ? o.field(k, c, v) : field.str());
      first = false;
    }
    out << "\n";
  }
}

RunInput input(const std::string& label, const std::string& dir,
               std::vector<std::pair<std::string, std::string>> metrics = {}) {
  RunInput in;
  in.label = label;
  in.run_dir = dir;
  in.metrics = std::move(metrics);
  return in;
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    root_ = fs::temp_directory_path() /
            ("teleop_report_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(root_);  // keep the evidence when a test fails
  }

  // Runs f, expects a std::runtime_error, returns its text.
  template <typename F>
  static std::string error_of(F&& f) {
    try {
      f();
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    ADD_FAILURE() << "no std::runtime_error thrown";
    return "";
  }

  static void expect_png(const fs::path& p) {
    ASSERT_TRUE(fs::exists(p)) << p;
    const std::string bytes = read_all(p);
    EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << p;
    // A blank canvas of this size compresses to a few hundred bytes; curves, text and grid make
    // tens of kilobytes.
    EXPECT_GT(bytes.size(), 10000u) << p;
  }

  fs::path root_;
};

TEST_F(ReportTest, OneRunTwoDofWritesFiguresScriptAndReport) {
  write_csv(root_ / "aftc", {});
  const fs::path out = root_ / "report";
  const RunInput run = input("aftc", (root_ / "aftc").string(),
                             {{"rms_error_late_rad", "0.0123"}, {"peak_torque_nm", "42.5"}});

  const ReportResult res = write_report({run}, out.string(), "Case 1");

  ASSERT_EQ(res.figures.size(), std::size(kFigures));
  for (std::size_t i = 0; i < res.figures.size(); ++i) {
    EXPECT_EQ(res.figures[i], (out / kFigures[i]).string());
    expect_png(res.figures[i]);
  }
  EXPECT_EQ(res.report_md, (out / "report.md").string());
  const std::string md = read_all(res.report_md);
  EXPECT_NE(md.find("# Case 1"), std::string::npos);
  EXPECT_NE(md.find("| metric | aftc |"), std::string::npos) << md;
  EXPECT_NE(md.find("| rms_error_late_rad | 0.0123 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| peak_torque_nm | 42.5 |"), std::string::npos) << md;
  for (const char* f : kFigures) {
    EXPECT_NE(md.find(std::string("](") + f + ")"), std::string::npos) << f;
  }
  EXPECT_NE(md.find(run.run_dir), std::string::npos);
  EXPECT_NE(md.find("| 2 | 301 |"), std::string::npos) << md;  // DOF and samples

  const std::string gp = read_all(out / "plots.gp");
  EXPECT_NE(gp.find("set datafile separator ','"), std::string::npos);
  EXPECT_NE(gp.find("'../aftc/trajectory.csv'"), std::string::npos) << gp;  // relative path
  EXPECT_NE(gp.find("{/Symbol t}_{ext,m}"), std::string::npos);  // the operator's: non-zero
  EXPECT_EQ(gp.find("{/Symbol t}_{ext,s}"), std::string::npos);  // the environment's: zero
  // The run's curves in the first colour, its label the legend (plain text).
  EXPECT_NE(gp.find("lc rgb '#0072B2' title 'aftc' noenhanced"), std::string::npos) << gp;
  EXPECT_NE(gp.find("# run 1: aftc, colour #0072B2"), std::string::npos) << gp;
}

TEST_F(ReportTest, EveryTitleIsWholeOnItsCanvas) {
  // A title as teleop-report makes them, and one with a word no 720 px canvas can hold.
  write_csv(root_ / "run", {});
  for (const std::string& title :
       {std::string("case3_environment_contact, aftc networked"),
        std::string("an_unbreakable_title_word_that_is_much_wider_than_seven_hundred_and_twenty_"
                    "pixels_at_13_pt")}) {
    const fs::path out = root_ / ("out" + std::to_string(title.size()));
    const ReportResult res =
        write_report({input("aftc-networked", (root_ / "run").string())}, out.string(), title);
    for (const std::string& f : res.figures) {
      const Image img = read_png(f);
      bool title_ink = false;
      for (int y = 0; y < 30; ++y)
        for (int x = 0; x < img.width; ++x) title_ink = title_ink || img.dark(x, y);
      EXPECT_TRUE(title_ink) << f << ": no title drawn";
      // A cut title leaves ink at the canvas's edges; nothing else reaches them.
      for (int y = 0; y < img.height; ++y) {
        for (const int x : {0, 1, 2, img.width - 3, img.width - 2, img.width - 1}) {
          ASSERT_FALSE(img.dark(x, y)) << f << " (" << img.width << " px wide): ink at x = " << x
                                       << ", y = " << y << ": the title is cut";
        }
      }
    }
  }
}

TEST_F(ReportTest, EventWindowsAreShadedBandsClippedToTheRun) {
  write_csv(root_ / "run", {});  // 0 to 3 s
  RunInput run = input("aftc", (root_ / "run").string());
  run.events = {{0.5, 1.5, "contact (passive)", false},
                {2.0, 8.0, "contact (passive)", false},
                {40.0, 48.0, "contact (non-passive)", false},
                {1.0, 2.0, "hold, slave", true}};
  const ReportResult res = write_report({run}, (root_ / "out").string(), "bands");
  for (const std::string& f : res.figures) expect_png(f);
  const std::string gp = read_all(root_ / "out" / "plots.gp");
  EXPECT_NE(gp.find("set object rect from first 0.5, graph 0 to first 1.5, graph 1 behind "
                    "fillcolor rgb '#009E73'"),
            std::string::npos)
      << gp;
  EXPECT_NE(gp.find("set object rect from first 2, graph 0 to first 3, graph 1 behind"),
            std::string::npos)
      << "clipped to the x range";
  EXPECT_EQ(gp.find("from first 40"), std::string::npos) << "outside the run: not drawn";
  EXPECT_EQ(gp.find("contact (non-passive)"), std::string::npos) << "nor in the legend";
  EXPECT_NE(gp.find("from first 1, graph 0 to first 2, graph 0.06 front"), std::string::npos)
      << "a hold: a strip along the bottom";
  // One legend entry per kind and panel: 4 figures of 2 sides x 2 joints, tracking's 2 joints,
  // delays' 1 = 19 panels.
  std::size_t entries = 0;
  for (std::size_t at = 0; (at = gp.find("title 'contact (passive)'", at)) != std::string::npos;
       ++at)
    ++entries;
  EXPECT_EQ(entries, 19u);
}

TEST_F(ReportTest, ErrorsOnALogScaleMarkTheLateWindowAndTheTolerance) {
  write_csv(root_ / "run", {});
  RunInput run = input("aftc", (root_ / "run").string());
  run.late_from_s = 2.0;
  run.settle_tol_rad = 0.02;
  const ReportResult res = write_report({run}, (root_ / "out").string(), "log");
  expect_png(res.figures[1]);
  EXPECT_EQ(fs::path(res.figures[1]).filename(), "error_log.png");
  const std::string gp = read_all(root_ / "out" / "plots.gp");
  const std::string fig = gp.substr(gp.find("# ---- error_log.png"));
  EXPECT_NE(fig.find("set logscale y"), std::string::npos);
  EXPECT_NE(fig.find(":(abs($"), std::string::npos) << "|e| drawn";
  EXPECT_NE(fig.find("set arrow from first 2, graph 0 to first 2, graph 1"), std::string::npos);
  EXPECT_NE(fig.find("set arrow from graph 0, first 0.02 to graph 1, first 0.02"),
            std::string::npos);
  // Down to 1e-4 of the largest |e| (0.3 rad here), so a few mrad late stay visible.
  EXPECT_NE(fig.find("set yrange ["), std::string::npos);
  EXPECT_NE(fig.find("unset logscale y"), std::string::npos) << "not leaking into later figures";
}

// The plot line of plots.gp's `figure` section whose title is `title`, or empty.
std::string plot_line(const std::string& gp, const std::string& figure, const std::string& title) {
  const std::string fig = gp.substr(gp.find("# ---- " + figure));
  const std::size_t at = fig.find("title '" + title + "'");
  if (at == std::string::npos) return "";
  const std::size_t from = fig.rfind('\n', at) + 1;
  return fig.substr(from, fig.find('\n', at) - from);
}

// Its line width ("lw 1.5"), 0 when it has none.
double line_width(const std::string& line) {
  const std::size_t at = line.find(" lw ");
  return at == std::string::npos ? 0.0 : std::stod(line.substr(at + 4));
}

// Under the paper channel the transport delay equals the age at use: a dashed line drawn like the
// solid one vanished under it. The age is a wide, half-transparent line drawn first, the transport
// delay a thinner dashed one on top.
TEST_F(ReportTest, TheTransportDelayStaysVisibleOnTheAgeAtUse) {
  CsvOptions o;
  o.extra_columns = {"delay_fwd", "delay_bwd"};
  write_csv(root_ / "run", o);
  const ReportResult res =
      write_report({input("paper", (root_ / "run").string())}, (root_ / "out").string(), "d");
  for (const std::string& f : res.figures) expect_png(f);
  const std::string gp = read_all(root_ / "out" / "plots.gp");
  for (const char* dir : {"fwd", "bwd"}) {
    const std::string age =
        plot_line(gp, "delays.png",
                  std::string(dir) + (dir[0] == 'f' ? " (master to slave)" : " (slave to master)") +
                      ": age at use");
    const std::string transport =
        plot_line(gp, "delays.png", std::string(dir) + ": transport delay");
    ASSERT_FALSE(age.empty()) << gp;
    ASSERT_FALSE(transport.empty()) << gp;
    EXPECT_LT(gp.find(age), gp.find(transport)) << "the transport delay drawn on top";
    EXPECT_GE(line_width(age), 2.0 * line_width(transport)) << age << "\n" << transport;
    EXPECT_NE(transport.find(" dt 2 "), std::string::npos) << transport;
    EXPECT_EQ(age.find(" dt "), std::string::npos) << age;
    EXPECT_NE(age.find("lc rgb '#80"), std::string::npos) << "half transparent: " << age;
  }
  EXPECT_NE(gp.find("# ---- delays.png: Delays: age at use (wide, light), transport delay (dashed, "
                    "dark, on top)"),
            std::string::npos);

  // Without the transport delay, the ages are plain solid lines and the caption names only them.
  write_csv(root_ / "ages", {});
  write_report({input("ages", (root_ / "ages").string())}, (root_ / "out2").string(), "a");
  const std::string gp2 = read_all(root_ / "out2" / "plots.gp");
  const std::string age = plot_line(gp2, "delays.png", "fwd (master to slave): age at use");
  EXPECT_EQ(line_width(age), 1.5) << age;
  EXPECT_NE(gp2.find("# ---- delays.png: Delays: age at use\n"), std::string::npos);
}

TEST_F(ReportTest, WithoutGroundTruthTheDelayEstimatesAreDrawnAndTheCaptionSaysWhy) {
  CsvOptions o;
  o.extra_columns = {"dTm_est", "dTs_est"};
  o.field = [](std::size_t, const std::string& col, double v) {
    return col == "dTm" || col == "dTs" ? std::string("nan") : std::to_string(v);
  };
  write_csv(root_ / "run", o);
  const ReportResult res =
      write_report({input("secured", (root_ / "run").string())}, (root_ / "out").string(), "s");
  expect_png(res.figures.back());
  const std::string gp = read_all(root_ / "out" / "plots.gp");
  const std::string fig = gp.substr(gp.find("# ---- delays.png"));
  const std::string est_col = std::to_string(1 + 12 * 2 + 2 + 1);  // dTm_est: after dTs
  EXPECT_NE(fig.find("using 1:" + est_col + " "), std::string::npos) << fig;
  EXPECT_NE(fig.find("fwd: estimated delay"), std::string::npos);
  const std::string md = read_all(res.report_md);
  EXPECT_NE(md.find("DDS-Security's full protection; the receivers' estimates delay_est are drawn"),
            std::string::npos)
      << md;
}

TEST_F(ReportTest, ReportMdFormatsMetricsListsInputFoldersAndWarnings) {
  write_csv(root_ / "copy", {});
  RunInput run = input("aftc-networked", (root_ / "copy").string(),
                       {{"controller", "\"aftc\""},
                        {"rms_error_late_rad", "null"},
                        {"delay_fwd_ms", "{\"p50\": 684.0712, \"p99\": 1208.34, \"max\": null}"},
                        {"safe_hold_s", "{\"master\": 0, \"slave\": 16.07}"}});
  run.source_dir = "/data/runs/case3-interrupted";
  run.notes = {"the master ended early, at t = 3.92 s"};
  const ReportResult res = write_report({run}, (root_ / "out").string(), "md");
  const std::string md = read_all(res.report_md);
  EXPECT_EQ(md.find("{\""), std::string::npos) << "no raw JSON:\n" << md;
  EXPECT_EQ(md.find("\"aftc\""), std::string::npos) << "strings unquoted:\n" << md;
  EXPECT_NE(md.find("| controller | aftc |"), std::string::npos) << md;
  EXPECT_NE(md.find("| rms_error_late_rad | n/a |"), std::string::npos) << md;
  // An object: one row per member, so that a cell holds one figure however many runs there are.
  EXPECT_NE(md.find("| delay_fwd_ms p50 | 684.1 |\n| delay_fwd_ms p99 | 1208 |\n"
                    "| delay_fwd_ms max | n/a |\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| safe_hold_s master | 0 |\n| safe_hold_s slave | 16.07 |\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("## Warnings\n\n- **aftc-networked**: the master ended early, at t = 3.92 s"),
            std::string::npos)
      << md;
  const std::string runs = md.substr(md.find("## Runs"));
  EXPECT_NE(runs.find("`/data/runs/case3-interrupted`"), std::string::npos) << runs;
  EXPECT_EQ(runs.find((root_ / "copy").string()), std::string::npos) << "not the report's copy";
}

TEST_F(ReportTest, ZeroExternalTorquesAreNotDrawn) {
  CsvOptions o;
  o.operator_torque = false;
  write_csv(root_ / "run", o);
  const ReportResult res =
      write_report({input("run", (root_ / "run").string())}, (root_ / "out").string(), "free");
  for (const std::string& f : res.figures) expect_png(f);
  const std::string gp = read_all(root_ / "out" / "plots.gp");
  EXPECT_EQ(gp.find("{/Symbol t}_{ext,"), std::string::npos);
  const std::string fig = gp.substr(gp.find("# ---- torques.png"));
  EXPECT_NE(fig.find("set title 'master, joint 2'"), std::string::npos) << fig;
}

TEST_F(ReportTest, TwoRunsThreeDofShareOneTablePanelsSideBySide) {
  write_csv(root_ / "aftc", with_dof(3));
  write_csv(root_ / "ftc", with_dof(3, 2.0));
  const fs::path out = root_ / "cmp";
  const std::vector<RunInput> runs = {
      input("aftc", (root_ / "aftc").string(),
            {{"rms_error_late_rad", "0.0123"}, {"bounded", "true"}}),
      input("ftc", (root_ / "ftc").string(),
            {{"rms_error_late_rad", "0.0456"}, {"chatter", "9.9"}})};

  const ReportResult res = write_report(runs, out.string(), "AFTC vs FTC");

  for (const std::string& f : res.figures) expect_png(f);
  const std::string md = read_all(res.report_md);
  EXPECT_NE(md.find("| metric | aftc | ftc |"), std::string::npos) << md;
  EXPECT_NE(md.find("| rms_error_late_rad | 0.0123 | 0.0456 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| bounded | true | - |"), std::string::npos) << md;
  EXPECT_NE(md.find("| chatter | - | 9.9 |"), std::string::npos) << md;
  EXPECT_NE(md.find(runs[1].run_dir), std::string::npos);

  const std::string gp = read_all(out / "plots.gp");
  EXPECT_NE(gp.find("set multiplot layout 3,2"), std::string::npos);  // tracking: joints x runs
  EXPECT_NE(gp.find("set multiplot layout 2,3"), std::string::npos);  // sides x joints
  EXPECT_NE(gp.find("set xrange [0:3]"), std::string::npos) << "x range shared by both runs";
}

TEST_F(ReportTest, RunsWithDifferentDofLeaveEmptyCells) {
  write_csv(root_ / "two", with_dof(2));
  write_csv(root_ / "three", with_dof(3));
  const std::vector<RunInput> runs = {input("two", (root_ / "two").string()),
                                      input("three", (root_ / "three").string())};
  const ReportResult res = write_report(runs, (root_ / "out").string(), "mixed");
  for (const std::string& f : res.figures) expect_png(f);
  EXPECT_NE(read_all(root_ / "out" / "plots.gp").find("set multiplot next"), std::string::npos);
  EXPECT_NE(read_all(res.report_md).find("No metrics were given."), std::string::npos);
}

// wave_energy.csv as teleop-report writes it for a wave run: every 1 ms step, E_wave [J].
void write_wave_energy(const fs::path& dir, double duration_s = 3.0) {
  std::ofstream out(dir / "wave_energy.csv");
  out << "t,E_wave\n";
  const auto steps = static_cast<std::size_t>(std::lround(duration_s / 0.001));
  for (std::size_t k = 0; k <= steps; ++k) {
    const double t = 0.001 * static_cast<double>(k);
    out << t << "," << std::sin(t) - 0.2 * t << "\n";
  }
}

constexpr const char* kLaws[] = {"aftc", "ftc", "pd", "wave", "tdpa"};

// A run of `law` in root/dir: trajectory.csv with the TDPA energies (every file of the field
// table has them), wave_energy.csv for a wave run; its label `label`, its law `law`.
RunInput law_run(const fs::path& root, const std::string& dir, const std::string& label,
                 const std::string& law, double rms = 0.01) {
  CsvOptions o;
  for (const char* prefix : {"energy_obs_m", "energy_obs_s", "energy_diss_m", "energy_diss_s"})
    for (int j = 1; j <= 2; ++j) o.extra_columns.push_back(prefix + ("_" + std::to_string(j)));
  write_csv(root / dir, o);
  if (law == "wave") write_wave_energy(root / dir);
  std::ostringstream rms_text;
  rms_text << rms;
  RunInput in = input(label, (root / dir).string(),
                      {{"controller", "\"" + law + "\""}, {"rms_error_late_rad", rms_text.str()}});
  in.controller = law;
  return in;
}

TEST_F(ReportTest, AnyNumberOfRunsEachWithItsLabelAndColour) {
  for (const std::size_t n : {1u, 2u, 5u, 7u}) {
    SCOPED_TRACE(std::to_string(n) + " runs");
    std::vector<RunInput> runs;
    for (std::size_t i = 0; i < n; ++i) {
      const std::string law = kLaws[i % 5];
      const std::string label = i < 5 ? law : law + "-" + std::to_string(i / 5 + 1);
      runs.push_back(law_run(root_, "n" + std::to_string(n) + "_" + label, label, law,
                             0.01 * static_cast<double>(i + 1)));
    }
    const fs::path out = root_ / ("out" + std::to_string(n));
    const ReportResult res = write_report(runs, out.string(), "laws");
    for (const std::string& f : res.figures) expect_png(f);

    const std::string gp = read_all(out / "plots.gp");
    const std::string md = read_all(res.report_md);
    const std::string errors =
        gp.substr(gp.find("# ---- position_errors.png"),
                  gp.find("# ---- error_log.png") - gp.find("# ---- position_errors.png"));
    std::string header = "| metric |", rms_row = "| rms_error_late_rad |";
    std::vector<std::string> colours;
    for (std::size_t i = 0; i < n; ++i) {
      const std::string& label = runs[i].label;
      const std::string colour = run_color(i);
      colours.push_back(colour);
      EXPECT_NE(gp.find("# run " + std::to_string(i + 1) + ": " + label + ", colour " + colour),
                std::string::npos)
          << label;
      // In every panel of the compared errors: the run's curve in its colour, its label the legend.
      std::size_t curves = 0;
      const std::string curve = "lc rgb '" + colour + "' title '" + label + "' noenhanced";
      for (std::size_t at = 0; (at = errors.find(curve, at)) != std::string::npos; ++at) ++curves;
      EXPECT_EQ(curves, 4u) << label << ": 2 sides x 2 joints";
      EXPECT_NE(md.find("| " + label + " | `" + colour + "` | " + kLaws[i % 5] + " |"),
                std::string::npos)
          << md;
      header += " " + label + " |";
      std::ostringstream rms;
      rms << 0.01 * static_cast<double>(i + 1);
      rms_row += " " + rms.str() + " |";
    }
    std::sort(colours.begin(), colours.end());
    EXPECT_EQ(std::unique(colours.begin(), colours.end()), colours.end()) << "a colour per run";
    EXPECT_NE(md.find(header + "\n"), std::string::npos) << "one column per run:\n" << md;
    EXPECT_NE(md.find(rms_row + "\n"), std::string::npos) << md;

    // The compared figures are as wide for 7 runs as for 1 (a panel per joint); a panel per run
    // goes at most 3 to a line.
    EXPECT_EQ(read_png(out / "position_errors.png").width, 2 * 720);
    EXPECT_EQ(read_png(out / "tracking.png").width,
              static_cast<int>(std::min<std::size_t>(n, 3)) * 720);
    const std::size_t lines = (n + 2) / 3;
    EXPECT_NE(gp.find("set multiplot layout " + std::to_string(2 * lines) + "," +
                      std::to_string(std::min<std::size_t>(n, 3)) +
                      " rowsfirst title \"laws: "
                      "Position tracking"),
              std::string::npos)
        << "tracking: 2 joints x " << lines << " lines of runs";
  }
}

TEST_F(ReportTest, PastTheSeventhRunTheColoursComeBackWithAnotherDash) {
  EXPECT_EQ(run_color(0), "#0072B2");
  EXPECT_EQ(run_color(7), run_color(0));
  EXPECT_EQ(run_dash(0), 1);
  EXPECT_NE(run_dash(7), run_dash(0));
  for (std::size_t i = 0; i < 7; ++i)
    for (std::size_t k = i + 1; k < 7; ++k) EXPECT_NE(run_color(i), run_color(k)) << i << " " << k;
}

TEST_F(ReportTest, LawFiguresAreDrawnExactlyWhenARunOfTheLawIsPresent) {
  const fs::path out = root_ / "out";
  auto figures = [&](const std::vector<std::string>& laws) {
    std::vector<RunInput> runs;
    for (const std::string& law : laws) runs.push_back(law_run(root_, law, law, law));
    const ReportResult res = write_report(runs, out.string(), "laws");
    std::vector<std::string> names;
    for (const std::string& f : res.figures) names.push_back(fs::path(f).filename().string());
    return names;
  };
  auto has = [](const std::vector<std::string>& v, const char* name) {
    return std::find(v.begin(), v.end(), name) != v.end();
  };

  std::vector<std::string> names = figures({"aftc", "ftc", "pd", "wave", "tdpa"});
  EXPECT_TRUE(has(names, "wave_energy.png"));
  EXPECT_TRUE(has(names, "tdpa_energy.png"));
  expect_png(out / "wave_energy.png");
  expect_png(out / "tdpa_energy.png");
  const std::string gp = read_all(out / "plots.gp");
  const std::string wave = gp.substr(gp.find("# ---- wave_energy.png"));
  // The wave run only (run 4), from its every-step wave_energy.csv: t, E_wave.
  EXPECT_NE(gp.find("f4_wave_energy = '../wave/wave_energy.csv'"), std::string::npos) << gp;
  EXPECT_NE(wave.find("plot f4_wave_energy skip 1 using 1:2 with lines"), std::string::npos)
      << wave.substr(0, 2000);
  EXPECT_EQ(wave.substr(0, wave.find("# ---- tdpa_energy.png")).find("plot f1 "),
            std::string::npos);
  const std::string tdpa = gp.substr(gp.find("# ---- tdpa_energy.png"));
  EXPECT_NE(tdpa.find("title 'E_{obs}'"), std::string::npos);
  EXPECT_NE(tdpa.find("title 'E_{diss}'"), std::string::npos);
  std::size_t tdpa_curves = 0;
  for (std::size_t at = 0; (at = tdpa.find("plot f5 ", at)) != std::string::npos; ++at)
    ++tdpa_curves;
  EXPECT_EQ(tdpa_curves, 4u) << "one panel per port: 2 sides x 2 joints, the TDPA run only";
  EXPECT_EQ(tdpa.find("f4 skip"), std::string::npos) << "no other run in it";
  const std::string md = read_all(out / "report.md");
  EXPECT_NE(md.find("](wave_energy.png)\n\nDrawn for the wave-variable runs only: wave."),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("](tdpa_energy.png)\n\nDrawn for the TDPA runs only: tdpa."), std::string::npos)
      << md;

  // The same folder, other runs: the laws' figures are gone with their runs.
  names = figures({"aftc", "ftc", "pd"});
  EXPECT_FALSE(has(names, "wave_energy.png"));
  EXPECT_FALSE(has(names, "tdpa_energy.png"));
  EXPECT_FALSE(fs::exists(out / "wave_energy.png"));
  EXPECT_FALSE(fs::exists(out / "tdpa_energy.png"));
  EXPECT_EQ(read_all(out / "report.md").find("wave_energy.png"), std::string::npos);

  names = figures({"wave"});
  EXPECT_TRUE(has(names, "wave_energy.png"));
  EXPECT_FALSE(fs::exists(out / "tdpa_energy.png"));
  names = figures({"tdpa", "aftc"});
  EXPECT_TRUE(has(names, "tdpa_energy.png"));
  EXPECT_FALSE(fs::exists(out / "wave_energy.png"));
  EXPECT_EQ(names.back(), "tdpa_energy.png");
}

TEST_F(ReportTest, AWaveRunWithoutItsChannelEnergyIsNamed) {
  RunInput run = law_run(root_, "wave", "wave", "wave");
  fs::remove(root_ / "wave" / "wave_energy.csv");
  const std::string msg = error_of([&] { write_report({run}, (root_ / "out").string(), "x"); });
  EXPECT_NE(msg.find((root_ / "wave" / "wave_energy.csv").string()), std::string::npos) << msg;
  std::ofstream(root_ / "wave" / "wave_energy.csv") << "t,E\n0,0\n";
  const std::string msg2 = error_of([&] { write_report({run}, (root_ / "out").string(), "x"); });
  EXPECT_NE(msg2.find("missing column 'E_wave'"), std::string::npos) << msg2;
}

TEST_F(ReportTest, ATdpaRunWithoutItsEnergiesIsNamed) {
  write_csv(root_ / "tdpa", {});  // no energy_obs_*, energy_diss_*
  RunInput run = input("tdpa", (root_ / "tdpa").string());
  run.controller = "tdpa";
  const std::string msg = error_of([&] { write_report({run}, (root_ / "out").string(), "x"); });
  EXPECT_NE(msg.find("'energy_obs_m_1'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("TDPA"), std::string::npos) << msg;
}

TEST_F(ReportTest, LabelsAndTitleWithGnuplotSpecialCharactersAreSafe) {
  write_csv(root_ / "run", {});
  const ReportResult res = write_report({input("it's_a {run}|x", (root_ / "run").string())},
                                        (root_ / "out").string(), "title with 'quotes' & _");
  for (const std::string& f : res.figures) expect_png(f);
  EXPECT_NE(read_all(res.report_md).find("it's_a {run}\\|x"), std::string::npos);
}

TEST_F(ReportTest, NewlinesAndBackslashesInTextCannotInjectGnuplotCommands) {
  write_csv(root_ / "run", {});
  const fs::path out = root_ / "out";
  const ReportResult res = write_report({input("a\\\nprint 'pwned' \\", (root_ / "run").string())},
                                        out.string(), "t\nset output '/dev/null' \\");
  for (const std::string& f : res.figures) expect_png(f);
  const std::string gp = read_all(out / "plots.gp");
  EXPECT_EQ(gp.find("\nprint"), std::string::npos) << gp;
  EXPECT_EQ(gp.find("\nset output '/dev/null'"), std::string::npos) << gp;
}

TEST_F(ReportTest, ColumnsAreFoundByNameNotPosition) {
  // Same data with t moved to the end: the script must reference t by its new column number.
  write_csv(root_ / "run", {});
  const fs::path csv = root_ / "run" / "trajectory.csv";
  std::istringstream in(read_all(csv));
  std::ostringstream moved;
  for (std::string line; std::getline(in, line);) {
    const std::size_t comma = line.find(',');
    moved << line.substr(comma + 1) << "," << line.substr(0, comma) << "\n";
  }
  std::ofstream(csv) << moved.str();

  const ReportResult res =
      write_report({input("run", (root_ / "run").string())}, (root_ / "out").string(), "moved");
  for (const std::string& f : res.figures) expect_png(f);
  const std::string last = std::to_string(1 + 12 * 2 + 2);  // t is now the last column
  EXPECT_NE(read_all(root_ / "out" / "plots.gp").find("using " + last + ":"), std::string::npos);
}

TEST_F(ReportTest, MissingColumnIsNamedWithTheFile) {
  CsvOptions o;
  o.drop_column = "es_2";
  write_csv(root_ / "run", o);
  const std::string msg = error_of([&] {
    write_report({input("run", (root_ / "run").string())}, (root_ / "out").string(), "x");
  });
  EXPECT_NE(msg.find("'es_2'"), std::string::npos) << msg;
  EXPECT_NE(msg.find((root_ / "run" / "trajectory.csv").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing column"), std::string::npos) << msg;
}

TEST_F(ReportTest, MissingDelayColumnIsNamed) {
  CsvOptions o;
  o.drop_column = "dTs";
  write_csv(root_ / "run", o);
  const std::string msg = error_of([&] {
    write_report({input("run", (root_ / "run").string())}, (root_ / "out").string(), "x");
  });
  EXPECT_NE(msg.find("'dTs'"), std::string::npos) << msg;
}

TEST_F(ReportTest, MissingRunDirectoryIsNamed) {
  write_csv(root_ / "good", {});
  const std::string missing = (root_ / "no_such_run").string();
  const std::string msg = error_of([&] {
    write_report({input("good", (root_ / "good").string()), input("bad", missing)},
                 (root_ / "out").string(), "x");
  });
  EXPECT_NE(msg.find(missing), std::string::npos) << msg;
  EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;
}

TEST_F(ReportTest, MissingTrajectoryFileIsNamed) {
  fs::create_directories(root_ / "empty_run");
  const std::string msg = error_of([&] {
    write_report({input("r", (root_ / "empty_run").string())}, (root_ / "out").string(), "x");
  });
  EXPECT_NE(msg.find((root_ / "empty_run" / "trajectory.csv").string()), std::string::npos) << msg;
}

TEST_F(ReportTest, NonNumericFieldNamesLineAndColumn) {
  CsvOptions o;
  o.field = [](std::size_t row, const std::string& col, double v) {
    return row == 4 && col == "Fm_1" ? std::string("oops") : std::to_string(v);
  };
  write_csv(root_ / "run", o);
  const std::string msg = error_of([&] {
    write_report({input("run", (root_ / "run").string())}, (root_ / "out").string(), "x");
  });
  // Data row 4 (0-based) is line 6 of the file.
  EXPECT_NE(msg.find("trajectory.csv:6: column 'Fm_1' = 'oops' is not a number"), std::string::npos)
      << msg;
}

TEST_F(ReportTest, HeaderOnlyCsvIsRejected) {
  write_csv(root_ / "run", {});
  const fs::path csv = root_ / "run" / "trajectory.csv";
  const std::string text = read_all(csv);
  std::ofstream(csv) << text.substr(0, text.find('\n') + 1);
  const std::string msg = error_of([&] {
    write_report({input("run", (root_ / "run").string())}, (root_ / "out").string(), "x");
  });
  EXPECT_NE(msg.find("no data rows"), std::string::npos) << msg;
}

TEST_F(ReportTest, NoRunsIsAnError) {
  EXPECT_THROW(write_report({}, (root_ / "out").string(), "x"), std::runtime_error);
}

TEST_F(ReportTest, GnuplotNotOnPathGivesAClearError) {
  write_csv(root_ / "run", {});
  const char* old = std::getenv("PATH");
  const std::string saved = old ? old : "";
  ::setenv("PATH", (root_ / "empty_bin").string().c_str(), 1);
  const std::string msg = error_of([&] {
    write_report({input("run", (root_ / "run").string())}, (root_ / "out").string(), "x");
  });
  ::setenv("PATH", saved.c_str(), 1);
  EXPECT_NE(msg.find("cannot run gnuplot"), std::string::npos) << msg;
  EXPECT_NE(msg.find("PATH"), std::string::npos) << msg;
}

TEST_F(ReportTest, GnuplotFailureQuotesItsMessage) {
  // A fake gnuplot that fails the way a broken script would.
  write_csv(root_ / "run", {});
  const fs::path bin = root_ / "bin";
  fs::create_directories(bin);
  std::ofstream(bin / "gnuplot") << "#!/bin/sh\necho 'line 7: boom' >&2\nexit 1\n";
  fs::permissions(bin / "gnuplot", fs::perms::owner_all);
  const char* old = std::getenv("PATH");
  const std::string saved = old ? old : "";
  ::setenv("PATH", (bin.string() + ":" + saved).c_str(), 1);
  const std::string msg = error_of([&] {
    write_report({input("run", (root_ / "run").string())}, (root_ / "out").string(), "x");
  });
  ::setenv("PATH", saved.c_str(), 1);
  EXPECT_NE(msg.find("gnuplot failed"), std::string::npos) << msg;
  EXPECT_NE(msg.find("plots.gp"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 7: boom"), std::string::npos) << msg;
  EXPECT_NE(msg.find("exit status 1"), std::string::npos) << msg;
}

}  // namespace
}  // namespace teleop::report
