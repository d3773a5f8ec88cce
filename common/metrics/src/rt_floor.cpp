// The deadline-miss floor: read from the benchmark's summary, or the documented default.
#include "teleop/metrics/rt_floor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "teleop/core/json.hpp"

namespace teleop::metrics {

RtFloor rt_floor() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("TELEOP_RT_FLOOR"); env != nullptr && *env != '\0')
    candidates.emplace_back(env);
  candidates.emplace_back("out/bench/pair/summary.json");
  for (const std::string& path : candidates) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) continue;
    try {
      const json::Json j = json::read_json_file(path);
      const double r = j["floor_miss_ratio"].num();
      if (std::isfinite(r) && r >= 0.0 && r <= 1.0) return {r, path};
    } catch (const std::exception&) {
      // not a floor file: try the next one
    }
  }
  return {kDefaultFloorMissRatio, "default"};
}

std::string deadline_warning(double miss_ratio, const RtFloor& floor) {
  const double limit = std::max(kFloorWarnFactor * floor.miss_ratio, kMinWarnMissRatio);
  if (!(miss_ratio > limit)) return "";
  char times[32] = "above";
  if (floor.miss_ratio > 0.0)
    std::snprintf(times, sizeof times, "%.1f x", miss_ratio / floor.miss_ratio);
  char b[400];
  std::snprintf(b, sizeof b,
                "deadline misses %.2f %% of the steps, %s this machine's floor of %.2f %% (%s): "
                "the loop was late more often than a bare 1 kHz loop here; expect larger delays "
                "and errors (measure the floor with make bench; see docs/results.md)",
                100.0 * miss_ratio, times, 100.0 * floor.miss_ratio, floor.source.c_str());
  return b;
}

}  // namespace teleop::metrics
