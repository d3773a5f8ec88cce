// One side's control step as the real-time thread runs it: newest remote sample in, torque out,
// plant advanced, own state and a log record out. The step itself is side::SideStep, the same as
// teleop-sim's. step() is noexcept and allocation-free (tested).
#pragma once

#include <cstdint>

#include "teleop/config/scenario.hpp"
#include "teleop/control/supervisor.hpp"
#include "teleop/side/side_step.hpp"
#include "teleop/core/mailbox.hpp"
#include "teleop/transport/sample.hpp"

namespace teleop::runtime {

/// A fixed-size record of one step for the recorder thread (trivially copyable).
struct StepLog {
  std::int64_t k = 0;
  double t = 0.0;
  double q[transport::kMaxJoints], dq[transport::kMaxJoints], e[transport::kMaxJoints],
      de[transport::kMaxJoints], S[transport::kMaxJoints], F[transport::kMaxJoints],
      ext[transport::kMaxJoints];
  std::uint64_t remote_seq = 0, remote_writer_sn = 0;
  std::int64_t remote_t_send_ns = 0, remote_t_recv_ns = 0;
  std::int64_t delay_est_ns = 0, offset_est_ns = 0;
  std::int64_t lateness_ns = 0;  ///< wake-up time minus the step's deadline
  bool have_remote = false;      ///< false until the first remote sample arrived
  bool new_remote = false;       ///< a sample arrived since the previous step
  double w_norm = 0.0;
  double age_s = 0.0;            ///< the watchdog's age of the remote sample in use
  double held_s = 0.0;           ///< how long since the sample in use arrived (its take)
  control::SafetyMode mode = control::SafetyMode::kNormal;
  std::uint8_t limit_flags = 0;  ///< control::LimitBit
};

/// The runtime's wrapper of the per-side step (side::SideStep, the same as teleop-sim's): the
/// mailbox and the monotonic clock in, the outgoing sample and the log record out.
template <int N>
class SideLoop {
 public:
  /// Builds the side's step from the scenario (may throw ConfigError). The remote side's initial
  /// state stands in until its first sample.
  void configure(const config::Scenario& sc, Side side);

  /// One control step k (t = k h) at `now_mono_ns` (CLOCK_MONOTONIC). Reads the newest remote
  /// sample from `inbox`, runs the side's step (controller, supervisor with `peer_lost`, DDS's
  /// verdict, the external torque, the plant over h), fills the state to publish and the log
  /// record. Real-time safe: noexcept, no allocation, no lock.
  void step(std::int64_t k, std::int64_t now_mono_ns, bool peer_lost,
            Mailbox<transport::StateSample>& inbox, transport::StateSample& out,
            StepLog& log) noexcept;

  double step_s() const noexcept { return side_.step_s(); }
  const Vec<N>& q() const noexcept { return side_.plant().q(); }
  const control::Supervisor<N>& supervisor() const noexcept { return side_.supervisor(); }
  /// Fresh samples whose seq was not above the previous one's (the endpoint makes this 0).
  std::uint64_t seq_violations() const noexcept { return seq_violations_; }

 private:
  side::SideStep<N> side_;
  transport::StateSample remote_{};
  side::Sample<N> remote_state_;
  bool have_remote_ = false;
  std::uint64_t seq_violations_ = 0;
};

}  // namespace teleop::runtime
