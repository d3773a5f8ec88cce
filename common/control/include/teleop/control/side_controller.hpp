// One side's controller as the loops use it: AFTC or FTC chosen at configure time.
#pragma once

#include "teleop/control/aftc.hpp"
#include "teleop/control/ftc.hpp"

namespace teleop::control {

template <int N>
class SideController {
 public:
  /// Configures the chosen law (may throw ConfigError); the other one stays idle.
  void configure(ControllerKind kind, const AftcParams& aftc, const FtcParams& ftc,
                 const dynamics::ArmParams<N>& nominal, double step_s) {
    kind_ = kind;
    if (kind == ControllerKind::kAftc)
      aftc_.configure(aftc, nominal, step_s);
    else
      ftc_.configure(ftc, nominal, step_s);
  }

  /// Real-time safe.
  void update(const ControllerInput<N>& in, ControllerOutput<N>& out) noexcept {
    if (kind_ == ControllerKind::kAftc)
      aftc_.update(in, out);
    else
      ftc_.update(in, out);
  }

  /// ||W_hat||_F for the AFTC, 0 for the FTC.
  double weight_norm() const noexcept {
    return kind_ == ControllerKind::kAftc ? aftc_.weights().norm() : 0.0;
  }

  ControllerKind kind() const noexcept { return kind_; }

 private:
  ControllerKind kind_ = ControllerKind::kAftc;
  Aftc<N> aftc_;
  Ftc<N> ftc_;
};

}  // namespace teleop::control
