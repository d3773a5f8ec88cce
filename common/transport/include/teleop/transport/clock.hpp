// The process's CLOCK_REALTIME for sample stamps, with an optional injected offset (tests score
// the clock-offset estimator by shifting one side's clock).
#pragma once

#include <time.h>

#include <atomic>
#include <cstdint>

namespace teleop::transport {

class RealtimeClock {
 public:
  explicit RealtimeClock(std::int64_t injected_offset_ns = 0) : offset_ns_(injected_offset_ns) {}
  /// Realtime now [ns] plus the injected offset. noexcept, no allocation (vDSO).
  std::int64_t now_ns() const noexcept {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec + offset_ns_;
  }
  std::int64_t injected_offset_ns() const noexcept { return offset_ns_; }

 private:
  std::int64_t offset_ns_;
};

}  // namespace teleop::transport
