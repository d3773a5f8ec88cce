// The real-time control thread's work (DESIGN.md section 5): ControlTick::run() is one 1 kHz
// tick (the side's step between the mailbox and the publisher's queue, the log record into the
// recorder's queue, the live figures for the status line), named and noexcept so that the
// no-allocation test drives exactly this; run_control_loop() is the thread around it (absolute
// deadlines on CLOCK_MONOTONIC, deadline misses, stop).
#pragma once

#include <semaphore.h>
#include <time.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>

#include "teleop/core/time.hpp"
#include "teleop/core/spsc_ring.hpp"
#include "teleop/runtime/side_loop.hpp"

namespace teleop::runtime {

/// What the control thread shares with the status line and the outputs (relaxed atomics).
struct Live {
  std::atomic<std::int64_t> k{0};
  std::atomic<double> max_e{0.0}, delay_est_ms{0.0};
  std::atomic<bool> have_remote{false};
  std::atomic<std::uint64_t> misses{0};
  std::atomic<int> mode{0};  // control::SafetyMode
  std::atomic<std::uint64_t> holds{0}, limit_steps{0};
  std::atomic<bool> done{false};
  std::atomic<std::int64_t> end_mono{0};  // when the loop ended (CLOCK_MONOTONIC)
};

/// The queues a tick feeds: the outgoing samples (and the publisher's semaphore), the log
/// records; and the mailbox it reads.
struct TickIo {
  Mailbox<transport::StateSample>* inbox = nullptr;
  SpscRing<transport::StateSample>* pub_q = nullptr;
  sem_t* pub_sem = nullptr;
  SpscRing<StepLog>* log_q = nullptr;
  Live* live = nullptr;
};

template <int N>
class ControlTick {
 public:
  ControlTick(SideLoop<N>& loop, const TickIo& io) noexcept : loop_(loop), io_(io) {}

  /// One tick: step k, due at `deadline_ns`, woken at `now_ns` (CLOCK_MONOTONIC), with DDS's
  /// verdict on the peer. Real-time safe: noexcept, no allocation, lock, log or throw.
  void run(std::int64_t k, std::int64_t deadline_ns, std::int64_t now_ns, bool peer_lost) noexcept {
    const std::int64_t lateness = now_ns - deadline_ns;
    if (lateness > period_ns_) ++misses_;
    loop_.step(k, now_ns, peer_lost, *io_.inbox, out_, log_);
    log_.lateness_ns = lateness;
    if (log_.mode == control::SafetyMode::kHold && prev_mode_ != control::SafetyMode::kHold &&
        holds_seen_ < hold_began_.size())
      hold_began_[holds_seen_++] = now_ns;
    if (log_.mode != control::SafetyMode::kHold && prev_mode_ == control::SafetyMode::kHold &&
        holds_ended_ < holds_seen_)
      hold_ended_[holds_ended_++] = now_ns;
    prev_mode_ = log_.mode;
    if (io_.pub_q->push(out_)) sem_post(io_.pub_sem);
    if (!io_.log_q->push(log_)) ++log_dropped_;
    double me = 0.0;
    for (int j = 0; j < N; ++j) me = std::max(me, std::abs(log_.e[j]));
    Live& live = *io_.live;
    live.k.store(k, std::memory_order_relaxed);
    live.max_e.store(me, std::memory_order_relaxed);
    live.have_remote.store(log_.have_remote, std::memory_order_relaxed);
    live.delay_est_ms.store(static_cast<double>(log_.delay_est_ns) * 1e-6,
                            std::memory_order_relaxed);
    live.misses.store(misses_, std::memory_order_relaxed);
    const control::SafetyCounters& c = loop_.supervisor().counters();
    live.mode.store(static_cast<int>(log_.mode), std::memory_order_relaxed);
    live.holds.store(c.hold_entries, std::memory_order_relaxed);
    live.limit_steps.store(c.torque_limit_steps + c.velocity_limit_steps + c.position_limit_steps,
                           std::memory_order_relaxed);
  }

  void set_period_ns(std::int64_t p) noexcept { period_ns_ = p; }
  std::uint64_t misses() const noexcept { return misses_; }
  std::uint64_t log_dropped() const noexcept { return log_dropped_; }
  const StepLog& log() const noexcept { return log_; }
  const transport::StateSample& out() const noexcept { return out_; }
  /// When the safe hold began (CLOCK_MONOTONIC), the first 64 times: for the delay from a
  /// peer's exit to the hold.
  const std::int64_t* hold_began() const noexcept { return hold_began_.data(); }
  std::size_t holds_seen() const noexcept { return holds_seen_; }
  /// When those holds ended (the i-th of the first holds_ended()); a hold without an end lasted
  /// to the end of the run.
  const std::int64_t* hold_ended() const noexcept { return hold_ended_.data(); }
  std::size_t holds_ended() const noexcept { return holds_ended_; }

 private:
  SideLoop<N>& loop_;
  TickIo io_;
  std::int64_t period_ns_ = 1'000'000;
  std::uint64_t misses_ = 0, log_dropped_ = 0;
  transport::StateSample out_{};
  StepLog log_{};
  control::SafetyMode prev_mode_ = control::SafetyMode::kNormal;
  std::array<std::int64_t, 64> hold_began_{}, hold_ended_{};
  std::size_t holds_seen_ = 0, holds_ended_ = 0;
};

/// The control thread: steps k_first .. steps-1 at start_mono_ns + k period (absolute
/// clock_nanosleep on CLOCK_MONOTONIC), each one ControlTick::run() with `peer_lost()` (DDS's
/// verdict: a real-time safe call); stops early when `stop` is set. Marks the end in the live
/// figures and wakes the publisher.
template <int N, typename PeerLost>
void run_control_loop(ControlTick<N>& tick, const TickIo& io, std::int64_t start_mono_ns,
                      std::int64_t period_ns, std::int64_t k_first, std::int64_t steps,
                      PeerLost&& peer_lost, const std::atomic<bool>& stop) noexcept {
  tick.set_period_ns(period_ns);
  for (std::int64_t k = k_first; k < steps; ++k) {
    const std::int64_t deadline = start_mono_ns + k * period_ns;
    const timespec ts = to_timespec(deadline);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    tick.run(k, deadline, mono_ns(), peer_lost());
    if (stop.load(std::memory_order_relaxed)) break;
  }
  io.live->end_mono.store(mono_ns());
  io.live->done.store(true);
  sem_post(io.pub_sem);
}

}  // namespace teleop::runtime
