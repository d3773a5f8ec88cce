// The operator at a console (docs/controller.md#the-operator-at-a-console): the master's virtual
// coupling to a person's joint reference, F_h = s (K_c (q_ref - q_m) - B_c dq_m), with the
// clutch (engage re-anchors the reference at the master's pose, so nothing jumps), the hand that
// lets go (input stale: s fades to zero) and the emergency stop (latched until the operator
// releases it and engages again). Evaluation is real-time safe.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "teleop/config/scenario.hpp"
#include "teleop/dynamics/plant.hpp"

namespace teleop::scenario {

/// What the master's tick hands its step about the console, every step.
template <int N>
struct ConsoleInput {
  Vec<N> q_ref = Vec<N>::Zero();  ///< the newest input's joint reference (as the console sent it)
  bool received = false;          ///< an input has arrived since the start
  bool engaged = false;           ///< the newest input's clutch
  bool stop = false;              ///< the newest input's emergency stop
  /// Seconds since the newest input arrived (infinite before the first).
  double age_s = std::numeric_limits<double>::infinity();
};

/// Bits of the coupling's state (the record's op_flags).
enum ConsoleBits : unsigned {
  kConsoleFresh = 1,    ///< the newest input is younger than stale_after_s
  kConsoleEngaged = 2,  ///< its clutch is engaged
  kConsoleStopPressed = 4,
  kConsoleStopLatched = 8,  ///< the emergency stop holds (until released and engaged again)
  kConsoleActive = 16,      ///< the coupling acts (fresh, engaged, not stopped)
};

template <int N>
class Coupling {
 public:
  Coupling() = default;
  Coupling(const config::ConsoleConfig& c, double h, const Vec<N>& q0) noexcept
      : c_(c), rate_(c.ramp_s > 0.0 ? h / c.ramp_s : 1.0), q_ref_(q0) {}

  bool enabled() const noexcept { return c_.enabled; }

  /// One step: updates the clutch, the stop latch and the fade from `in`, and returns F_h at the
  /// master's (q, dq). Zero when no console is configured.
  Vec<N> torque(const ConsoleInput<N>& in, const Vec<N>& q, const Vec<N>& dq) noexcept {
    if (!c_.enabled) return Vec<N>::Zero();
    fresh_ = in.received && in.age_s <= c_.stale_after_s;
    if (fresh_) {
      if (in.stop) {
        stop_latched_ = true;
        disengaged_since_stop_ = false;
      } else if (stop_latched_) {
        // Released: the latch clears once the operator has disengaged and engages again.
        if (!in.engaged) {
          disengaged_since_stop_ = true;
        } else if (disengaged_since_stop_) {
          stop_latched_ = false;
        }
      }
    }
    engaged_ = in.engaged;
    stop_pressed_ = in.stop;
    const bool active = fresh_ && in.engaged && !stop_latched_;
    if (active && !active_) offset_ = q - in.q_ref;  // engage: re-anchor at the master's pose
    active_ = active;
    if (active) q_ref_ = in.q_ref + offset_;
    // This step's force with the fade as it stands, then the fade's step: the first engaged step
    // acts with the fade from before it (0 after a release), and the last with what is left.
    const double s = scale_;
    used_ = s;
    scale_ = active ? std::min(1.0, scale_ + rate_) : std::max(0.0, scale_ - rate_);
    if (s == 0.0) return Vec<N>::Zero();
    // Saturated: a reference far from the arm (a slider thrown, a bad console) pulls with at most
    // max_torque_nm per joint, not with K_c times the distance.
    const Vec<N> f = s * (c_.stiffness_nm_rad * (q_ref_ - q) - c_.damping_nms_rad * dq);
    return f.cwiseMax(-c_.max_torque_nm).cwiseMin(c_.max_torque_nm);
  }

  /// The emergency stop holds: both sides stay in the safe hold.
  bool stop_latched() const noexcept { return stop_latched_; }
  bool active() const noexcept { return active_; }
  /// A console is configured and its input is stale (none for stale_after_s, or none yet).
  bool stale() const noexcept { return c_.enabled && !fresh_; }
  /// The reference in effect (re-anchored), and the fade s in [0, 1] the last step acted with.
  const Vec<N>& reference() const noexcept { return q_ref_; }
  double scale() const noexcept { return used_; }
  unsigned bits() const noexcept {
    return (fresh_ ? kConsoleFresh : 0u) | (engaged_ ? kConsoleEngaged : 0u) |
           (stop_pressed_ ? kConsoleStopPressed : 0u) | (stop_latched_ ? kConsoleStopLatched : 0u) |
           (active_ ? kConsoleActive : 0u);
  }

 private:
  config::ConsoleConfig c_;
  double rate_ = 1.0;  ///< the fade's change per step (h / ramp_s)
  Vec<N> q_ref_ = Vec<N>::Zero(), offset_ = Vec<N>::Zero();
  double scale_ = 0.0;  ///< the fade the next step acts with
  double used_ = 0.0;   ///< the fade the last step acted with
  bool fresh_ = false, engaged_ = false, stop_pressed_ = false, active_ = false;
  bool stop_latched_ = false, disengaged_since_stop_ = false;
};

}  // namespace teleop::scenario
