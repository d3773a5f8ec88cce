// The safety layer around one side's controller (docs/safety.md): a watchdog on the age of the
// newest remote sample, a safe hold, a smooth return, per-joint limits enforced after all of it,
// and a latched fault hold when the torque or the side's own state is not finite or absurd.
// The simulator and the networked loop run this same code. update() is noexcept and
// allocation-free (tested).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "teleop/control/side_controller.hpp"
#include "teleop/core/side.hpp"
#include "teleop/dynamics/planar_arm.hpp"

namespace teleop::control {

/// Watchdog and safe-hold settings (scenario `safety`; CHOICE).
struct SafetyParams {
  bool enabled = true;
  double watchdog_age_s = 2.5;       ///< hold when the newest remote sample is older [s]
  double resume_after_s = 0.1;       ///< fresh data this long before leaving the hold [s]
  double ramp_s = 0.5;               ///< blend from the hold torque into the controller's [s]
  double max_torque_step_nm = 0.2;   ///< per step, while entering or leaving the hold [N m]
  double hold_kp_nm_rad = 200.0;     ///< slave: spring to where the hold began
  double hold_kd_nms_rad = 30.0;     ///< slave: damping
  double master_kd_nms_rad = 10.0;   ///< master: damping
  bool gravity_compensation = true;  ///< add the nominal g(q) in the hold

  void validate(Problems& problems) const {
    problems.require_positive("watchdog_age_s", watchdog_age_s);
    problems.require_at_least("resume_after_s", resume_after_s, 0.0);
    problems.require_at_least("ramp_s", ramp_s, 0.0);
    problems.require_positive("max_torque_step_nm", max_torque_step_nm);
    problems.require_at_least("hold_kp_nm_rad", hold_kp_nm_rad, 0.0);
    problems.require_at_least("hold_kd_nms_rad", hold_kd_nms_rad, 0.0);
    problems.require_at_least("master_kd_nms_rad", master_kd_nms_rad, 0.0);
  }
};

/// Per-joint limits (scenario `<side>.limits`). Each list is empty (off) or has dof entries.
struct LimitParams {
  std::vector<double> torque_nm, velocity_rad_s, position_min_rad, position_max_rad;
  double wall_stiffness_nm_rad = 200.0;  ///< soft position wall
  double brake_damping_nms_rad =
      100.0;  ///< braking past the velocity limit, and the wall's damping

  bool any() const noexcept {
    return !torque_nm.empty() || !velocity_rad_s.empty() || !position_min_rad.empty() ||
           !position_max_rad.empty();
  }
  void validate(Problems& problems, int dof) const {
    auto sized = [&](const char* name, const std::vector<double>& v) {
      if (!v.empty() && static_cast<int>(v.size()) != dof)
        problems.add(name, std::to_string(v.size()) + " values",
                     "empty (off) or " + std::to_string(dof) + " values (one per joint)");
    };
    sized("torque_nm", torque_nm);
    sized("velocity_rad_s", velocity_rad_s);
    sized("position_min_rad", position_min_rad);
    sized("position_max_rad", position_max_rad);
    for (std::size_t k = 0; k < torque_nm.size(); ++k)
      problems.require_positive("torque_nm[" + std::to_string(k) + "]", torque_nm[k]);
    for (std::size_t k = 0; k < velocity_rad_s.size(); ++k)
      problems.require_positive("velocity_rad_s[" + std::to_string(k) + "]", velocity_rad_s[k]);
    if (position_min_rad.size() == position_max_rad.size()) {
      for (std::size_t k = 0; k < position_min_rad.size(); ++k) {
        if (!(position_min_rad[k] < position_max_rad[k]))
          problems.add("position_min_rad[" + std::to_string(k) + "]", position_min_rad[k],
                       "must be below position_max_rad[" + std::to_string(k) + "]");
      }
    } else if (!position_min_rad.empty() && !position_max_rad.empty()) {
      problems.add("position_min_rad", "", "needs as many values as position_max_rad");
    }
    problems.require_at_least("wall_stiffness_nm_rad", wall_stiffness_nm_rad, 0.0);
    problems.require_at_least("brake_damping_nms_rad", brake_damping_nms_rad, 0.0);
  }
};

/// What the layer is doing this step (recorded; 0 is the paper's plain control).
enum class SafetyMode : std::uint8_t { kNormal = 0, kHold = 1, kResume = 2 };
const char* to_string(SafetyMode m) noexcept;

/// Which limits acted this step (bits).
enum LimitBit : std::uint8_t { kTorqueLimit = 1, kVelocityLimit = 2, kPositionLimit = 4 };

/// Why the side faulted (the first reason seen).
enum class Fault : std::uint8_t { kNone = 0, kState, kTorque };
inline const char* to_string(Fault f) noexcept {
  return f == Fault::kState    ? "its own state was not finite or absurd"
         : f == Fault::kTorque ? "the torque was not finite or absurd"
                               : "none";
}

/// Beyond this a joint position [rad], velocity [rad/s] or torque [N m] is no physical arm's:
/// a diverged model or a broken computation.
inline constexpr double kAbsurd = 1e6;

/// Counts since configure().
struct SafetyCounters {
  std::uint64_t hold_steps = 0, hold_entries = 0, resumes = 0;
  std::uint64_t torque_limit_steps = 0, velocity_limit_steps = 0, position_limit_steps = 0;
  std::uint64_t fault_steps = 0;  ///< steps whose torque or own state was refused
  Fault fault = Fault::kNone;     ///< the first fault
  std::int64_t fault_step = -1;   ///< the step count (since configure) at the first fault
};

template <int N>
class Supervisor {
 public:
  using VecN = Vec<N>;

  /// May throw ConfigError (configuration time only).
  void configure(const SafetyParams& safety, const LimitParams& limits,
                 const dynamics::ArmParams<N>& nominal, Side side, double step_s) {
    Problems pr;
    safety.validate(pr);
    limits.validate(pr, N);
    pr.throw_if_any("safety");
    p_ = safety;
    master_ = side == Side::kMaster;
    h_ = step_s;
    arm_ = dynamics::PlanarArm<N>(nominal);
    auto fill = [](const std::vector<double>& v, double off, VecN& out) {
      for (int k = 0; k < N; ++k) out(k) = v.empty() ? off : v[static_cast<std::size_t>(k)];
    };
    constexpr double inf = std::numeric_limits<double>::infinity();
    fill(limits.torque_nm, inf, tau_max_);
    fill(limits.velocity_rad_s, inf, dq_max_);
    fill(limits.position_min_rad, -inf, q_min_);
    fill(limits.position_max_rad, inf, q_max_);
    wall_k_ = limits.wall_stiffness_nm_rad;
    brake_b_ = limits.brake_damping_nms_rad;
    resume_steps_ = static_cast<std::int64_t>(std::ceil(p_.resume_after_s / h_ - 1e-9));
    ramp_steps_ = static_cast<std::int64_t>(std::ceil(p_.ramp_s / h_ - 1e-9));
    reset();
  }

  /// Back to the state right after configure (normal mode, nothing counted).
  void reset() noexcept {
    mode_ = SafetyMode::kNormal;
    first_ = true;
    slewing_ = false;
    fresh_steps_ = ramp_k_ = slew_normal_k_ = 0;
    step_k_ = 0;
    prev_tau_.setZero();
    q_hold_.setZero();
    flags_ = 0;
    stop_ = false;
    counters_ = SafetyCounters{};
  }

  /// One step. `age_s`: how old the newest remote sample is; `peer_lost`: DDS says the peer's
  /// deadline was missed or its liveliness lost. Runs the controller unless holding (its state,
  /// e.g. the AFTC's weights, is frozen in the hold) and writes the torque to apply into `tau`.
  /// A torque or own state that is not finite or beyond kAbsurd latches the safe hold for the
  /// rest of the run (the controller, whose state may be spoilt, no longer runs) and is counted;
  /// the torque applied is then the hold's, or zero where that is not finite either.
  void update(SideController<N>& ctrl, const ControllerInput<N>& in, double age_s, bool peer_lost,
              ControllerOutput<N>& out, VecN& tau) noexcept {
    ++step_k_;
    if (counters_.fault != Fault::kNone || !sane(in.q) || !sane(in.dq)) {
      fault_hold(Fault::kState, in, out, tau);
      return;
    }
    control_step(ctrl, in, age_s, peer_lost, out, tau);
    if (!sane(tau)) fault_hold(Fault::kTorque, in, out, tau);
  }

  /// The operator's emergency stop (the master's latch, or the master's flag on the slave):
  /// holds like stale data, whether the watchdog is on or not, until cleared.
  void set_stop(bool stop) noexcept { stop_ = stop; }
  bool stopped() const noexcept { return stop_; }

  SafetyMode mode() const noexcept { return mode_; }
  std::uint8_t limit_flags() const noexcept { return flags_; }  ///< this step's LimitBits
  const SafetyCounters& counters() const noexcept { return counters_; }
  const SafetyParams& params() const noexcept { return p_; }

 private:
  static bool sane(const VecN& v) noexcept {
    return v.allFinite() && v.cwiseAbs().maxCoeff() <= kAbsurd;
  }

  void fault_hold(Fault why, const ControllerInput<N>& in, ControllerOutput<N>& out,
                  VecN& tau) noexcept {
    if (counters_.fault == Fault::kNone) {
      counters_.fault = why;
      counters_.fault_step = step_k_ - 1;
      if (mode_ != SafetyMode::kHold) enter_hold(in);
    }
    mode_ = SafetyMode::kHold;
    flags_ = 0;
    ++counters_.fault_steps;
    ++counters_.hold_steps;
    out.e = in.q - in.q_remote;
    out.de = in.dq - in.dq_remote;
    out.F = hold_torque(in);
    tau = sane(out.F) ? out.F : VecN::Zero();
    prev_tau_ = tau;
  }

  void control_step(SideController<N>& ctrl, const ControllerInput<N>& in, double age_s,
                    bool peer_lost, ControllerOutput<N>& out, VecN& tau) noexcept {
    const bool stale = stop_ || (p_.enabled && (peer_lost || !(age_s <= p_.watchdog_age_s)));
    switch (mode_) {
      case SafetyMode::kNormal:
        if (stale) enter_hold(in);
        break;
      case SafetyMode::kHold:
        fresh_steps_ = stale ? 0 : fresh_steps_ + 1;
        if (fresh_steps_ > resume_steps_) {
          mode_ = SafetyMode::kResume;
          ramp_k_ = 0;
          ++counters_.resumes;
        }
        break;
      case SafetyMode::kResume:
        if (stale) {
          enter_hold(in);
        } else if (++ramp_k_ >= ramp_steps_) {
          mode_ = SafetyMode::kNormal;  // the slew below may still be catching up
        }
        break;
    }

    VecN target;
    if (mode_ == SafetyMode::kHold) {
      ++counters_.hold_steps;
      out.e = in.q - in.q_remote;
      out.de = in.dq - in.dq_remote;
      out.F = hold_torque(in);
      target = out.F;
    } else {
      ctrl.update(in, out);
      if (mode_ == SafetyMode::kResume) {
        const double a =
            ramp_steps_ > 0 ? static_cast<double>(ramp_k_) / static_cast<double>(ramp_steps_) : 1.0;
        target = (1.0 - a) * hold_torque(in) + a * out.F;
      } else {
        target = out.F;
      }
    }

    if (first_) {
      tau = target;  // nothing acted before: no step to limit
      first_ = false;
    } else if (slewing_ || mode_ != SafetyMode::kNormal) {
      // Entering and leaving the hold: max_torque_step_nm per step. Back in normal mode the
      // allowed step grows by max_torque_step_nm every step until the torque has caught up: a
      // fixed limit can trail a controller whose torque moves faster than it for ever, and a
      // rate limit in the loop is a lag that made a resumed pair oscillate and diverge.
      const bool normal = mode_ == SafetyMode::kNormal;
      const double step =
          p_.max_torque_step_nm * (normal ? 1.0 + static_cast<double>(slew_normal_k_) : 1.0);
      slew_normal_k_ = normal ? slew_normal_k_ + 1 : 0;
      const VecN d = target - prev_tau_;
      if (normal && d.cwiseAbs().maxCoeff() <= step) {
        tau = target;  // caught up: plain control from the next step on
        slewing_ = false;
      } else {
        tau = prev_tau_ + d.cwiseMax(-step).cwiseMin(step);
        slewing_ = true;
      }
    } else {
      tau = target;
    }
    apply_limits(in, tau);
    prev_tau_ = tau;
  }

  void enter_hold(const ControllerInput<N>& in) noexcept {
    mode_ = SafetyMode::kHold;
    q_hold_ = in.q;
    fresh_steps_ = 0;
    slewing_ = true;
    ++counters_.hold_entries;
  }

  VecN gravity(const VecN& q) const noexcept {
    return p_.gravity_compensation ? arm_.gravity(q) : VecN::Zero();
  }

  VecN hold_torque(const ControllerInput<N>& in) const noexcept {
    if (master_) return gravity(in.q) - p_.master_kd_nms_rad * in.dq;
    return gravity(in.q) + p_.hold_kp_nm_rad * (q_hold_ - in.q) - p_.hold_kd_nms_rad * in.dq;
  }

  void apply_limits(const ControllerInput<N>& in, VecN& tau) noexcept {
    flags_ = 0;
    const VecN g = arm_.gravity(in.q);
    for (int j = 0; j < N; ++j) {
      const double q = in.q(j), dq = in.dq(j);
      // Position: past a bound, no torque further out than a spring-damper back inside.
      if (q > q_max_(j)) {
        const double wall = g(j) - wall_k_ * (q - q_max_(j)) - brake_b_ * dq;
        if (tau(j) > wall) {
          tau(j) = wall;
          flags_ |= kPositionLimit;
        }
      } else if (q < q_min_(j)) {
        const double wall = g(j) - wall_k_ * (q - q_min_(j)) - brake_b_ * dq;
        if (tau(j) < wall) {
          tau(j) = wall;
          flags_ |= kPositionLimit;
        }
      }
      // Velocity: past the bound, no torque that accelerates further; brake instead.
      if (dq > dq_max_(j)) {
        const double brake = g(j) - brake_b_ * (dq - dq_max_(j));
        if (tau(j) > brake) {
          tau(j) = brake;
          flags_ |= kVelocityLimit;
        }
      } else if (dq < -dq_max_(j)) {
        const double brake = g(j) - brake_b_ * (dq + dq_max_(j));
        if (tau(j) < brake) {
          tau(j) = brake;
          flags_ |= kVelocityLimit;
        }
      }
      // Torque: a hard clamp, last.
      if (std::abs(tau(j)) > tau_max_(j)) {
        tau(j) = std::clamp(tau(j), -tau_max_(j), tau_max_(j));
        flags_ |= kTorqueLimit;
      }
    }
    if (flags_ & kTorqueLimit) ++counters_.torque_limit_steps;
    if (flags_ & kVelocityLimit) ++counters_.velocity_limit_steps;
    if (flags_ & kPositionLimit) ++counters_.position_limit_steps;
  }

  SafetyParams p_;
  bool master_ = true;
  double h_ = 0.001;
  dynamics::PlanarArm<N> arm_;
  VecN tau_max_ = VecN::Constant(std::numeric_limits<double>::infinity());
  VecN dq_max_ = tau_max_, q_max_ = tau_max_, q_min_ = -tau_max_;
  double wall_k_ = 200.0, brake_b_ = 100.0;
  std::int64_t resume_steps_ = 100, ramp_steps_ = 500;

  SafetyMode mode_ = SafetyMode::kNormal;
  bool first_ = true, slewing_ = false;
  std::int64_t fresh_steps_ = 0, ramp_k_ = 0;
  std::int64_t slew_normal_k_ = 0;  // steps of the slew in normal mode
  std::int64_t step_k_ = 0;         // update() calls since configure
  VecN prev_tau_ = VecN::Zero(), q_hold_ = VecN::Zero();
  std::uint8_t flags_ = 0;
  bool stop_ = false;  ///< the operator's emergency stop (set_stop)
  SafetyCounters counters_;
};

inline const char* to_string(SafetyMode m) noexcept {
  switch (m) {
    case SafetyMode::kNormal:
      return "normal";
    case SafetyMode::kHold:
      return "SAFE HOLD";
    case SafetyMode::kResume:
      return "resuming";
  }
  return "unknown";
}

}  // namespace teleop::control
