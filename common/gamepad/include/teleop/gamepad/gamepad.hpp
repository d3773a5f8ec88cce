// The operator's game controller (SDL2): its sticks and three buttons read as a PadState, the
// sticks turned into a joint reference, and the rumble as a cue of the coupling torque.
#pragma once

#include <array>
#include <string>

struct _SDL_GameController;  // SDL's own type, declared here so the header needs no SDL headers

namespace teleop::gamepad {

/// One reading of the controller.
struct PadState {
  /// Left x, left y, right x, right y, each -1..1 after the deadzone; y is positive up (SDL's
  /// is positive down), so pushing a stick away from the operator gives a positive value.
  std::array<double, 4> axes{};
  /// Presses since the last poll (edges, not levels, so one press acts once however long it is
  /// held): South (A) toggles engage, East (B) is the emergency stop, Back/Select releases it.
  /// A pad pulled out during the poll still reports its presses, with connected = false, so
  /// that a stop pressed just before is not lost.
  bool engage_pressed = false, stop_pressed = false, release_pressed = false;
  bool connected = false;
};

/// How the sticks drive the joints.
struct Mapping {
  double speed_rad_s = 1.0;  // joint speed at full stick
  double deadzone = 0.1;     // stick travel, as a fraction of full, read as zero
};

/// A stick value after the deadzone: 0 inside it, and the rest rescaled to reach 1 at full
/// travel, so the output has no step at the deadzone's edge. Clamped to -1..1; NaN gives 0.
double apply_deadzone(double v, double deadzone) noexcept;

/// Integrates the sticks into a joint reference: joint j gets axis j (left x, left y, right x,
/// right y) at dq = speed * axis over dt; joints beyond 4 are unchanged. Nothing changes when
/// dt is not a positive finite number or q_ref is null.
void integrate(const PadState& s, const Mapping& m, double dt, double* q_ref, int dof) noexcept;

/// Rumble amplitude in 0..1 from a coupling torque magnitude: min(1, |tau| / full_scale_nm);
/// 0 when full_scale_nm is not positive or either value is not finite.
double rumble_amplitude(double tau_norm_nm, double full_scale_nm) noexcept;

/// Owns SDL's joystick and game controller subsystems (no video: a console program has no
/// window) and one open controller: the first one, or device `index`. A controller plugged in
/// later, or again after it was pulled, is opened at the next poll. Use it from one thread:
/// poll() drains SDL's whole event queue, so nothing else in the process should read it.
class Gamepad {
 public:
  /// Throws std::runtime_error with SDL_GetError() when SDL cannot initialise. Having no
  /// controller is not an error: poll() says connected = false until one appears.
  explicit Gamepad(int index = -1);
  ~Gamepad();
  Gamepad(const Gamepad&) = delete;
  Gamepad& operator=(const Gamepad&) = delete;

  /// Pumps SDL's events (hot plug, button presses) and reads the sticks and buttons.
  PadState poll(double deadzone = Mapping{}.deadzone) noexcept;
  /// Both motors at amplitude01 (clamped to 0..1) for duration_ms; false when no controller is
  /// open or it cannot rumble.
  bool rumble(double amplitude01, int duration_ms) noexcept;
  /// The open controller's name, "" when none.
  std::string name() const;

 private:
  void open(int device_index) noexcept;
  void close() noexcept;

  int index_;
  _SDL_GameController* ctrl_ = nullptr;
  int instance_id_ = -1;  // SDL's id of the open joystick, to match removal and button events
};

}  // namespace teleop::gamepad
