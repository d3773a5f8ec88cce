// The process's CLOCK_REALTIME for sample stamps, with an optional injected offset (tests score
// the clock-offset estimator by shifting one side's clock).
#pragma once

#include <atomic>
#include <cstdint>

#include "teleop/core/time.hpp"

namespace teleop::transport {

class RealtimeClock {
 public:
  explicit RealtimeClock(std::int64_t injected_offset_ns = 0) : offset_ns_(injected_offset_ns) {}
  /// Realtime now [ns] plus the injected offset. noexcept, no allocation (vDSO).
  std::int64_t now_ns() const noexcept {
    return realtime_ns() + offset_ns_;
  }
  std::int64_t injected_offset_ns() const noexcept { return offset_ns_; }

 private:
  std::int64_t offset_ns_;
};

}  // namespace teleop::transport
