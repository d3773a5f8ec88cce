// A WebSocket client's bounded queue of frames waiting to be sent. A client that reads slower
// than frames come loses the oldest waiting frames, so it never holds back the monitor or the
// other clients, and it always gets the newest state next.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>

namespace teleop::monitor {

using Frame = std::shared_ptr<const std::string>;

/// Not thread-safe: the network thread owns it.
class FrameQueue {
 public:
  /// `capacity` >= 1 frames waiting (the one being written is not counted).
  explicit FrameQueue(std::size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}

  /// Queues `f`; when full, drops the oldest waiting frame first. Returns false if it dropped.
  bool push(Frame f) {
    bool kept_all = true;
    if (q_.size() >= capacity_) {
      q_.pop_front();
      ++dropped_;
      kept_all = false;
    }
    q_.push_back(std::move(f));
    return kept_all;
  }
  /// The oldest waiting frame, removed; null when empty.
  Frame pop() {
    if (q_.empty()) return nullptr;
    Frame f = std::move(q_.front());
    q_.pop_front();
    return f;
  }
  std::size_t size() const noexcept { return q_.size(); }
  std::size_t capacity() const noexcept { return capacity_; }
  std::uint64_t dropped() const noexcept { return dropped_; }

 private:
  std::size_t capacity_;
  std::deque<Frame> q_;
  std::uint64_t dropped_ = 0;
};

}  // namespace teleop::monitor
