// The game controller through SDL2's game controller API: hot plug, the sticks with their
// deadzone, the three buttons as edges, the rumble.
#include "teleop/gamepad/gamepad.hpp"

#include <SDL.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace teleop::gamepad {
namespace {

constexpr Uint32 kSubsystems = SDL_INIT_GAMECONTROLLER | SDL_INIT_JOYSTICK;

// SDL's axes run -32768..32767; dividing by 32767 makes full travel 1 both ways (the clamp in
// apply_deadzone takes care of -32768).
double axis_value(SDL_GameController* c, SDL_GameControllerAxis a) noexcept {
  return static_cast<double>(SDL_GameControllerGetAxis(c, a)) / 32767.0;
}

}  // namespace

double apply_deadzone(double v, double deadzone) noexcept {
  if (!std::isfinite(v)) return 0.0;
  v = std::clamp(v, -1.0, 1.0);
  // A deadzone outside 0..1 means none, or all: no value would pass a deadzone of 1.
  const double dz = std::isfinite(deadzone) ? std::clamp(deadzone, 0.0, 1.0) : 0.0;
  if (dz >= 1.0) return 0.0;
  const double mag = std::abs(v);
  if (mag <= dz) return 0.0;
  return std::copysign((mag - dz) / (1.0 - dz), v);
}

void integrate(const PadState& s, const Mapping& m, double dt, double* q_ref, int dof) noexcept {
  if (q_ref == nullptr || !(dt > 0.0) || !std::isfinite(dt) || !std::isfinite(m.speed_rad_s)) {
    return;
  }
  const int n = std::min(dof, static_cast<int>(s.axes.size()));
  for (int j = 0; j < n; ++j) q_ref[j] += m.speed_rad_s * s.axes[j] * dt;
}

double rumble_amplitude(double tau_norm_nm, double full_scale_nm) noexcept {
  if (!std::isfinite(tau_norm_nm) || !std::isfinite(full_scale_nm) || full_scale_nm <= 0.0) {
    return 0.0;
  }
  return std::min(1.0, std::abs(tau_norm_nm) / full_scale_nm);
}

Gamepad::Gamepad(int index) : index_(index) {
  // SDL otherwise turns SIGINT and SIGTERM into an SDL_QUIT event, and the program that owns
  // this pad would no longer stop on Ctrl-C through its own handlers.
  SDL_SetHint(SDL_HINT_NO_SIGNAL_HANDLERS, "1");
  // With no window there is no focus to lose; SDL must deliver the controller's events anyway.
  SDL_SetHint(SDL_HINT_JOYSTICK_ALLOW_BACKGROUND_EVENTS, "1");
  // SDL_InitSubSystem counts: several owners (a test's virtual device, two pads) may init and
  // quit independently.
  if (SDL_InitSubSystem(kSubsystems) != 0) {
    throw std::runtime_error(std::string("SDL cannot initialise the game controller subsystem: ") +
                             SDL_GetError());
  }
  if (index_ >= 0) {
    open(index_);
  } else {
    for (int i = 0; i < SDL_NumJoysticks() && ctrl_ == nullptr; ++i) open(i);
  }
}

Gamepad::~Gamepad() {
  close();
  SDL_QuitSubSystem(kSubsystems);
}

void Gamepad::open(int device_index) noexcept {
  if (ctrl_ != nullptr || device_index < 0) return;
  if (index_ >= 0 && device_index != index_) return;
  // A joystick SDL has no mapping for is not a game controller: its axes and buttons have no
  // known meaning, so it is not opened.
  if (!SDL_IsGameController(device_index)) return;
  ctrl_ = SDL_GameControllerOpen(device_index);
  if (ctrl_ == nullptr) return;
  instance_id_ = SDL_JoystickInstanceID(SDL_GameControllerGetJoystick(ctrl_));
}

void Gamepad::close() noexcept {
  if (ctrl_ == nullptr) return;
  SDL_GameControllerClose(ctrl_);
  ctrl_ = nullptr;
  instance_id_ = -1;
}

PadState Gamepad::poll(double deadzone) noexcept {
  PadState s;
  // The buttons come from the events, not from the state at this instant: a press shorter
  // than the poll period is still seen, and a held button acts once.
  SDL_Event e;
  while (SDL_PollEvent(&e) != 0) {
    switch (e.type) {
      case SDL_CONTROLLERDEVICEADDED:
        open(e.cdevice.which);  // a device index here; ignored while one is open
        break;
      case SDL_CONTROLLERDEVICEREMOVED:
        if (e.cdevice.which == instance_id_) close();  // an instance id here
        break;
      case SDL_CONTROLLERBUTTONDOWN:
        if (e.cbutton.which != instance_id_) break;
        if (e.cbutton.button == SDL_CONTROLLER_BUTTON_A) s.engage_pressed = true;
        if (e.cbutton.button == SDL_CONTROLLER_BUTTON_B) s.stop_pressed = true;
        if (e.cbutton.button == SDL_CONTROLLER_BUTTON_BACK) s.release_pressed = true;
        break;
      default:
        break;
    }
  }
  // A pad removed and another one added by the time of this poll: the removal closed the old one
  // and the ADDED event may have come first; look again.
  if (ctrl_ == nullptr && index_ < 0) {
    for (int i = 0; i < SDL_NumJoysticks() && ctrl_ == nullptr; ++i) open(i);
  } else if (ctrl_ == nullptr) {
    if (index_ < SDL_NumJoysticks()) open(index_);
  }
  // A pad pulled within this poll still reports what it pressed before it left, so that an
  // emergency stop is never lost; its sticks read zero.
  if (ctrl_ == nullptr || SDL_GameControllerGetAttached(ctrl_) != SDL_TRUE) return s;
  s.connected = true;
  s.axes[0] = apply_deadzone(axis_value(ctrl_, SDL_CONTROLLER_AXIS_LEFTX), deadzone);
  s.axes[1] = apply_deadzone(-axis_value(ctrl_, SDL_CONTROLLER_AXIS_LEFTY), deadzone);
  s.axes[2] = apply_deadzone(axis_value(ctrl_, SDL_CONTROLLER_AXIS_RIGHTX), deadzone);
  s.axes[3] = apply_deadzone(-axis_value(ctrl_, SDL_CONTROLLER_AXIS_RIGHTY), deadzone);
  return s;
}

bool Gamepad::rumble(double amplitude01, int duration_ms) noexcept {
  if (ctrl_ == nullptr) return false;
  const double a = std::isfinite(amplitude01) ? std::clamp(amplitude01, 0.0, 1.0) : 0.0;
  const auto level = static_cast<Uint16>(std::lround(a * 0xFFFF));
  const auto ms = static_cast<Uint32>(std::max(0, duration_ms));
  return SDL_GameControllerRumble(ctrl_, level, level, ms) == 0;
}

std::string Gamepad::name() const {
  if (ctrl_ == nullptr) return {};
  const char* n = SDL_GameControllerName(ctrl_);
  return n != nullptr ? n : "";
}

}  // namespace teleop::gamepad
