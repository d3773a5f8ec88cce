// Latest-value mailbox between one writer thread and one reader thread (triple buffer):
// lock-free, wait-free, no allocation. The reader always gets the newest complete value.
#pragma once

#include <atomic>
#include <cstdint>

namespace teleop {

template <typename T>
class Mailbox {
 public:
  /// Writer thread.
  void write(const T& v) noexcept {
    buf_[back_] = v;
    // Publish back as the new middle; take the old middle as the next back buffer.
    const std::uint32_t old = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);
    back_ = old & kIndex;
  }

  /// Reader thread. True (and `out` set) when a value newer than the last read is there.
  bool read(T& out) noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    const std::uint32_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndex;
    out = buf_[front_];
    return true;
  }

 private:
  static constexpr std::uint32_t kFresh = 4, kIndex = 3;
  T buf_[3]{};
  std::uint32_t back_ = 0;                // writer's
  std::uint32_t front_ = 1;               // reader's
  std::atomic<std::uint32_t> middle_{2};  // shared: index | kFresh
};

}  // namespace teleop
