// One side's control step, transport-free (DESIGN.md sections 5 and 9): the controller's input
// from the local plant and the remote sample in use, the supervisor (watchdog, safe hold,
// limits), the operator's torque (master) or the environment's (slave), the plant's step over h,
// and the sample that goes out. teleop-sim runs one for each side every step; the runtime runs
// one per tick between its mailbox and its publisher. The same code offline and on the wire.
#pragma once

#include <cstdint>

#include "teleop/config/scenario.hpp"
#include "teleop/control/side_controller.hpp"
#include "teleop/control/supervisor.hpp"
#include "teleop/core/side.hpp"
#include "teleop/dynamics/plant.hpp"
#include "teleop/scenario/external.hpp"

namespace teleop::side {

/// What one side sends each step, and what the other's controller reads.
template <int N>
struct Sample {
  Vec<N> q = Vec<N>::Zero(), dq = Vec<N>::Zero(), ddq = Vec<N>::Zero();
};

/// One step's outcome, for the outgoing sample and the recording.
template <int N>
struct StepResult {
  Sample<N> out;  ///< q, dq at t (before the step) and the acceleration the step produced
  Vec<N> tau = Vec<N>::Zero();  ///< the torque that acted: after the safe hold and the limits
  /// Master: the operator's torque F_h. Slave: the environment's joint torque plus the contact's
  /// J^T F (F_e as it acted).
  Vec<N> ext = Vec<N>::Zero();
  Vec<N> e = Vec<N>::Zero(), de = Vec<N>::Zero(), S = Vec<N>::Zero();  ///< as the controller saw
  double w_norm = 0.0;  ///< ||W_hat||_F (AFTC), 0 (FTC)
  control::SafetyMode mode = control::SafetyMode::kNormal;
  std::uint8_t limit_flags = 0;  ///< control::LimitBit
};

template <int N>
class SideStep {
 public:
  /// Builds the controller, supervisor, plant and external torques of `side` from the scenario
  /// (may throw ConfigError; configuration time only).
  void configure(const config::Scenario& sc, Side side);

  /// The step at t = k h with the remote sample in use, its age [s] (the watchdog's) and DDS's
  /// verdict on the peer. noexcept and allocation-free.
  const StepResult<N>& step(double t, const Sample<N>& remote, double age_s,
                            bool peer_lost) noexcept;

  /// The state the other side assumes before this side's first sample: (q(0), 0, 0).
  const Sample<N>& initial() const noexcept { return initial_; }
  Side side() const noexcept { return side_; }
  double step_s() const noexcept { return h_; }
  const dynamics::Plant<N>& plant() const noexcept { return plant_; }
  const control::Supervisor<N>& supervisor() const noexcept { return sup_; }
  const StepResult<N>& result() const noexcept { return r_; }

 private:
  Side side_ = Side::kMaster;
  double h_ = 0.001;
  control::SideController<N> ctrl_;
  control::Supervisor<N> sup_;
  dynamics::Plant<N> plant_;
  scenario::Operator<N> op_;
  scenario::Environment<N> env_;
  Sample<N> initial_;
  control::ControllerInput<N> in_;
  control::ControllerOutput<N> ctrl_out_;
  StepResult<N> r_;
};

extern template class SideStep<2>;
extern template class SideStep<3>;

}  // namespace teleop::side
