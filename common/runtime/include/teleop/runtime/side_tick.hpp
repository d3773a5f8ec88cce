// The real-time control thread's work (docs/design.md#real-time): SideTick::update() is one
// 1 kHz tick, the whole of it in one function: the newest remote sample from the mailbox, the
// side's step (side::SideStep, the same as teleop-sim's), the outgoing sample into the
// publisher's queue, the step's record into the recorder's queue. run_control_loop() is the
// thread around it: SCHED_FIFO and locked memory before the first tick, absolute deadlines on
// CLOCK_MONOTONIC, stop. Everything derived from the records (holds, the status line's figures)
// is the recorder's, off the real-time thread.
#pragma once

#include <semaphore.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cstdint>

#include "teleop/core/mailbox.hpp"
#include "teleop/core/spsc_ring.hpp"
#include "teleop/core/time.hpp"
#include "teleop/recording/step_record.hpp"
#include "teleop/side/side_step.hpp"
#include "teleop/transport/sample.hpp"

namespace teleop::runtime {

/// What the control thread hands the recorder each step (trivially copyable): the side's record,
/// and what the recorder needs to join the shim's ground truth and to time the holds.
struct TickRecord {
  std::int64_t k = 0;
  std::int64_t wake_mono_ns = 0;  ///< when the tick ran (CLOCK_MONOTONIC)
  recording::SideRecord rec;      ///< delay (the truth) and age are the recorder's to fill
  std::uint64_t remote_writer_sn = 0;
  double held_s = 0.0;       ///< how long since the sample in use arrived
  bool have_remote = false;  ///< a remote sample has arrived (until then: the initial stand-in)
  bool new_remote = false;   ///< it arrived since the previous step
};

/// How a tick went (as ros2_control's update() returns).
enum class TickStatus {
  kOk,
  kFault,  ///< the supervisor refused the torque or the own state: the side holds (latched)
};

/// The queues a tick feeds and the mailbox it reads.
struct TickQueues {
  Mailbox<transport::StateSample>* inbox = nullptr;
  SpscRing<transport::StateSample>* pub_q = nullptr;
  sem_t* pub_sem = nullptr;
  SpscRing<TickRecord>* log_q = nullptr;
  /// Master with a console (scenario operator.console): the console reader's newest input.
  Mailbox<transport::OperatorSample>* console = nullptr;
};

template <int N>
class SideTick {
 public:
  /// Builds the side's step from the scenario (may throw ConfigError). The remote side's initial
  /// state stands in until its first sample.
  void configure(const config::Scenario& sc, Side side);
  /// The queues and the mailbox the ticks use (before the first update()).
  void attach(const TickQueues& io) noexcept { io_ = io; }

  /// One tick: step k, due at `deadline_ns`, woken at `now_ns` (CLOCK_MONOTONIC), with DDS's
  /// verdict on the peer. Real-time safe: noexcept, no allocation, lock, log or throw (tested).
  /// From a fault on (the supervisor refused the torque or the state) nothing is published, nor
  /// ever a sample the receiver's checks would reject (both counted in unpublished()).
  TickStatus update(std::int64_t k, std::int64_t deadline_ns, std::int64_t now_ns,
                    bool peer_lost) noexcept;

  double step_s() const noexcept { return step_.step_s(); }
  void set_period_ns(std::int64_t p) noexcept { period_ns_ = p; }
  const control::Supervisor<N>& supervisor() const noexcept { return step_.supervisor(); }
  std::uint64_t misses() const noexcept { return misses_; }
  std::uint64_t log_dropped() const noexcept { return log_dropped_; }
  std::uint64_t unpublished() const noexcept { return unpublished_; }
  /// Fresh samples whose seq was not above the previous one's (the endpoint makes this 0).
  std::uint64_t seq_violations() const noexcept { return seq_violations_; }
  const TickRecord& last() const noexcept { return log_; }
  const transport::StateSample& out() const noexcept { return out_; }

 private:
  void read_remote(std::int64_t now_ns) noexcept;
  void read_console(std::int64_t now_ns) noexcept;
  void fill_sample(std::int64_t k, const side::Sample<N>& s) noexcept;

  side::SideStep<N> step_;
  TickQueues io_;
  std::int64_t period_ns_ = 1'000'000;
  transport::StateSample remote_{}, out_{};
  transport::SampleLimits limits_;
  side::Sample<N> remote_state_;
  transport::OperatorSample op_{};
  scenario::ConsoleInput<N> console_in_;
  bool have_remote_ = false, fresh_ = false;
  double age_ = 0.0;
  TickRecord log_{};
  std::uint64_t misses_ = 0, log_dropped_ = 0, unpublished_ = 0, seq_violations_ = 0;
};

/// The control thread's set-up, done by the thread itself before its first tick: SCHED_FIFO at
/// `priority` and mlockall (errno-style codes; 0 for done). A failure is the caller's warning.
struct RealtimeSetup {
  bool tried = false;
  int fifo_error = 0;
  int mlock_error = 0;
};
RealtimeSetup make_realtime(int priority = 80) noexcept;

/// The control thread: steps k_first .. steps-1 at start_mono_ns + k period (absolute
/// clock_nanosleep on CLOCK_MONOTONIC), each one SideTick::update() with `peer_lost()` (DDS's
/// verdict: a real-time safe call); stops early when `stop` is set. After an overrun the missed
/// ticks run back to back (docs/design.md#real-time says why). Sets `done` at the end and wakes
/// the publisher.
template <int N, typename PeerLost>
void run_control_loop(SideTick<N>& tick, const TickQueues& io, std::int64_t start_mono_ns,
                      std::int64_t period_ns, std::int64_t k_first, std::int64_t steps,
                      PeerLost&& peer_lost, const std::atomic<bool>& stop,
                      std::atomic<bool>& done) noexcept {
  tick.set_period_ns(period_ns);
  for (std::int64_t k = k_first; k < steps; ++k) {
    const std::int64_t deadline = start_mono_ns + k * period_ns;
    const timespec ts = to_timespec(deadline);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    tick.update(k, deadline, mono_ns(), peer_lost());
    if (stop.load(std::memory_order_relaxed)) break;
  }
  done.store(true);
  sem_post(io.pub_sem);
}

extern template class SideTick<2>;
extern template class SideTick<3>;

}  // namespace teleop::runtime
