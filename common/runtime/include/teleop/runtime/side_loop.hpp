// One side's control step as the real-time thread runs it: newest remote sample in, torque out,
// plant advanced, own state and a log record out. The same controller, plant and scenario code as
// teleop-sim. step() is noexcept and allocation-free (tested).
#pragma once

#include <cstdint>

#include "teleop/config/scenario.hpp"
#include "teleop/control/side_controller.hpp"
#include "teleop/control/supervisor.hpp"
#include "teleop/dynamics/plant.hpp"
#include "teleop/scenario/external.hpp"
#include "teleop/transport/mailbox.hpp"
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
  control::SafetyMode mode = control::SafetyMode::kNormal;
  std::uint8_t limit_flags = 0;  ///< control::LimitBit
};

template <int N>
class SideLoop {
 public:
  /// Builds controller, plant and external torques for `side` from the scenario (may throw
  /// ConfigError). The remote side's initial state stands in until its first sample.
  void configure(const config::Scenario& sc, bool master);

  /// One control step k (t = k h) at `now_mono_ns` (CLOCK_MONOTONIC). Reads the newest remote
  /// sample from `inbox`, computes the torque (controller, then the supervisor's watchdog, safe
  /// hold and limits; `peer_lost` is DDS's deadline/liveliness verdict), integrates the plant
  /// over h, fills the state to publish and the log record.
  /// Real-time safe: noexcept, no allocation, no lock.
  void step(std::int64_t k, std::int64_t now_mono_ns, bool peer_lost,
            transport::Mailbox<transport::StateSample>& inbox, transport::StateSample& out,
            StepLog& log) noexcept;

  double step_s() const noexcept { return h_; }
  const Vec<N>& q() const noexcept { return plant_.q(); }
  const control::Supervisor<N>& supervisor() const noexcept { return sup_; }
  /// Fresh samples whose seq was not above the previous one's (the endpoint makes this 0).
  std::uint64_t seq_violations() const noexcept { return seq_violations_; }

 private:
  bool master_ = true;
  double h_ = 0.001;
  control::SideController<N> ctrl_;
  control::Supervisor<N> sup_;
  dynamics::Plant<N> plant_;
  scenario::Operator<N> op_;
  scenario::Environment<N> env_;
  transport::StateSample remote_{};
  bool have_remote_ = false;
  std::uint64_t seq_violations_ = 0;
  control::ControllerInput<N> in_;
  control::ControllerOutput<N> out_;
  Vec<N> tau_ = Vec<N>::Zero();
};

}  // namespace teleop::runtime
