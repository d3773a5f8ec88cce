// Bounded single-producer single-consumer ring of trivially copyable records, lock-free.
#pragma once

#include <atomic>
#include <cstddef>
#include <type_traits>
#include <vector>

namespace teleop {

template <typename T>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  /// Capacity is rounded up to a power of two; storage is allocated here, never later.
  explicit SpscRing(std::size_t capacity) {
    std::size_t c = 1;
    while (c < capacity) c <<= 1;
    buf_.resize(c);
    mask_ = c - 1;
  }

  /// Producer side. False when full (the record is not stored; the caller counts it).
  bool push(const T& v) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) > mask_) return false;
    buf_[head & mask_] = v;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side: copies up to `max` records into `out`, returns how many.
  std::size_t pop(T* out, std::size_t max) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    std::size_t n = head - tail;
    if (n > max) n = max;
    for (std::size_t k = 0; k < n; ++k) out[k] = buf_[(tail + k) & mask_];
    tail_.store(tail + n, std::memory_order_release);
    return n;
  }

  std::size_t capacity() const noexcept { return mask_ + 1; }

 private:
  std::vector<T> buf_;
  std::size_t mask_ = 0;
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
};

}  // namespace teleop
