// The deadline-miss floor: where a run finds it, and when its own misses deserve a warning.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "teleop/metrics/rt_floor.hpp"

namespace teleop::metrics {
namespace {

namespace fs = std::filesystem;

TEST(RtFloor, WarnsOnlyWellAboveTheFloor) {
  const RtFloor floor{0.004, "summary.json"};
  EXPECT_EQ(deadline_warning(0.004, floor), "");
  EXPECT_EQ(deadline_warning(0.012, floor), "") << "3 x is the limit, not above it";
  const std::string w = deadline_warning(0.02, floor);
  EXPECT_NE(w.find("deadline misses 2.00 % of the steps, 5.0 x this machine's floor of 0.40 % "
                   "(summary.json)"),
            std::string::npos)
      << w;
  EXPECT_EQ(deadline_warning(NAN, floor), "") << "no steps, no warning";
  // A floor of 0 (the benchmark missed nothing) still needs 0.1 % before it warns.
  EXPECT_EQ(deadline_warning(0.0005, {0.0, "f"}), "");
  EXPECT_NE(deadline_warning(0.002, {0.0, "f"}).find("above this machine's floor of 0.00 %"),
            std::string::npos);
}

TEST(RtFloor, ReadFromTheBenchmarksSummaryElseTheDefault) {
  const fs::path dir = fs::temp_directory_path() / ("rt_floor_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path summary = dir / "summary.json";
  std::ofstream(summary) << "{\n  \"pair_seconds\": 60,\n  \"floor_miss_ratio\": 0.0031,\n"
                            "  \"master\": {\"deadline_misses\": 352}\n}\n";
  ::setenv("TELEOP_RT_FLOOR", summary.c_str(), 1);
  const RtFloor from_file = rt_floor();
  EXPECT_DOUBLE_EQ(from_file.miss_ratio, 0.0031);
  EXPECT_EQ(from_file.source, summary.string());
  std::ofstream(summary) << "not json";
  const RtFloor fallback = rt_floor();  // unreadable: the next candidate, then the default
  ::unsetenv("TELEOP_RT_FLOOR");
  if (!fs::exists("out/bench/pair/summary.json")) {
    EXPECT_DOUBLE_EQ(fallback.miss_ratio, kDefaultFloorMissRatio);
    EXPECT_EQ(fallback.source, "default");
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace teleop::metrics
