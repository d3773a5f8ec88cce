// The machine's floor for deadline misses (tests/bench/bench_pair.sh measures it) and the warning
// a run gets when its own miss ratio is well above it.
#pragma once

#include <string>

namespace teleop::metrics {

/// What a bare 1 kHz loop misses on this machine, and where that figure came from.
struct RtFloor {
  double miss_ratio = 0.0;  ///< deadline misses over periods, in [0, 1]
  std::string source;       ///< the file it was read from, or "default"
};

/// The floor used when no measurement is found: 0.5 % of the periods, the middle of what the
/// shared 2-core VMs gave (0.2-0.9 %, docs/results.md).
inline constexpr double kDefaultFloorMissRatio = 0.005;
/// "Well above": more than this many times the floor (and more than kMinWarnMissRatio).
inline constexpr double kFloorWarnFactor = 3.0;
inline constexpr double kMinWarnMissRatio = 0.001;

/// The floor from, in this order: the file named by $TELEOP_RT_FLOOR, out/bench/pair/summary.json
/// (relative to the working directory; `make bench` writes it), else kDefaultFloorMissRatio.
/// A file is read for its "floor_miss_ratio"; one that cannot be read is skipped. Not real-time
/// safe (file I/O).
RtFloor rt_floor();

/// "deadline misses 2.1 % of the steps, 4.2 x this machine's floor of 0.50 % (default): ..." when
/// `miss_ratio` is more than kFloorWarnFactor x the floor and more than kMinWarnMissRatio; empty
/// otherwise (a NaN ratio included).
std::string deadline_warning(double miss_ratio, const RtFloor& floor);

}  // namespace teleop::metrics
