// One side's control step, transport-free (docs/design.md#the-step): the controller's input from
// the local plant and the remote sample in use, the supervisor (watchdog, safe hold, limits, the
// fault hold), the operator's torque (master) or the environment's (slave), the plant's step over
// h, and the sample that goes out. teleop-sim runs one for each side every step; the runtime runs
// one per tick between its mailbox and its publisher. The same code offline and on the wire.
#pragma once

#include <cstdint>
#include <optional>

#include "teleop/config/scenario.hpp"
#include "teleop/control/side_controller.hpp"
#include "teleop/control/supervisor.hpp"
#include "teleop/core/side.hpp"
#include "teleop/dynamics/plant.hpp"
#include "teleop/recording/step_record.hpp"
#include "teleop/scenario/console.hpp"
#include "teleop/scenario/external.hpp"

namespace teleop::side {

/// What one side sends each step, and what the other's controller reads: the state, what a law
/// needs beyond it (the wave, the cumulative port energy; zero for the laws that do not use
/// them) and the step time it was taken at (t < 0: the stand-in before the first sample).
template <int N>
struct Sample {
  Vec<N> q = Vec<N>::Zero(), dq = Vec<N>::Zero(), ddq = Vec<N>::Zero();
  Vec<N> wave = Vec<N>::Zero(), energy = Vec<N>::Zero();
  double t = -1.0;
  /// The master's emergency stop is latched (docs/safety.md#the-emergency-stop): the slave holds.
  bool stop = false;
  bool finite() const noexcept {
    return q.allFinite() && dq.allFinite() && ddq.allFinite() && wave.allFinite() &&
           energy.allFinite();
  }
};

template <int N>
class SideStep {
 public:
  /// Builds the controller, supervisor, plant and external torques of `side` from the scenario
  /// (may throw ConfigError; configuration time only).
  void configure(const config::Scenario& sc, Side side);

  /// The step at t = k h with the remote sample in use, its age [s] (the watchdog's) and DDS's
  /// verdict on the peer. Fills this side's own fields of `rec` (q, dq, ddq, e, de, S, tau,
  /// tau_ext, the law's wave and energy fields, w_norm, mode, limits; the others are the
  /// caller's; on the master also the console's op_in, q_ref, op_flags, op_age, op_scale) and
  /// returns the sample that goes out: q, dq at t, the acceleration the step
  /// produced, the law's wave and energy, t. noexcept and allocation-free.
  const Sample<N>& step(double t, const Sample<N>& remote, double age_s, bool peer_lost,
                        recording::SideRecord& rec) noexcept;

  /// Master: the console's input for the next step() (docs/controller.md#the-operator-at-a-console);
  /// the tick sets it from the console's mailbox, teleop-sim from a recorded session.
  void set_console_input(const scenario::ConsoleInput<N>& in) noexcept { console_in_ = in; }
  const scenario::Coupling<N>& coupling() const noexcept { return coupling_; }

  /// The state the other side assumes before this side's first sample: (q(0), 0, 0).
  const Sample<N>& initial() const noexcept { return initial_; }
  Side side() const noexcept { return side_; }
  double step_s() const noexcept { return h_; }
  const dynamics::Plant<N>& plant() const noexcept { return plant_; }
  const control::Supervisor<N>& supervisor() const noexcept { return sup_; }
  /// The supervisor refused a torque or this side's state (docs/safety.md): held from then on.
  bool faulted() const noexcept { return sup_.counters().fault != control::Fault::kNone; }

 private:
  Side side_ = Side::kMaster;
  double h_ = 0.001;
  control::SideController<N> ctrl_;
  control::Supervisor<N> sup_;
  dynamics::Plant<N> plant_;
  scenario::Operator<N> op_;
  scenario::Coupling<N> coupling_;
  scenario::ConsoleInput<N> console_in_;
  std::optional<dynamics::PlanarArm<N>> device_arm_;  ///< master.device_gravity_compensation
  scenario::Environment<N> env_;
  Sample<N> initial_;
  control::ControllerInput<N> in_;
  control::ControllerOutput<N> ctrl_out_;
  Vec<N> tau_ = Vec<N>::Zero(), ext_ = Vec<N>::Zero();
  Sample<N> out_;
};

extern template class SideStep<2>;
extern template class SideStep<3>;

}  // namespace teleop::side
