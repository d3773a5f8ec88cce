// A game controller that exists only inside this process (SDL's virtual joystick), for the
// tests of code that reads a pad: no device and no display are needed. SDL's virtual devices
// are per process, so a test that drives a pad this way runs the pad's reader in-process too.
// Header-only; the test links SDL2::SDL2.
#pragma once

#include <SDL.h>

#include <cstdint>
#include <string>

namespace teleop::testing {

/// The rumble as the virtual device was last asked for it (SDL calls the device's Rumble
/// callback from the thread that calls SDL_GameControllerRumble, or that updates the joysticks
/// when a rumble's duration runs out and SDL stops it with 0, 0).
struct RumbleSeen {
  std::uint16_t low = 0, high = 0;
  int calls = 0;
};

/// A virtual game controller with SDL's standard layout: 6 axes (SDL_GameControllerAxis order)
/// and 15 buttons (SDL_GameControllerButton order, A up to DPAD_RIGHT). Attached at
/// construction, detached at destruction; not copyable (SDL holds a pointer to it).
class VirtualPad {
 public:
  explicit VirtualPad(const char* name = "teleop virtual pad") : name_(name) {
    // Counted by SDL: the code under test may init and quit the same subsystems on its own.
    if (SDL_InitSubSystem(SDL_INIT_GAMECONTROLLER | SDL_INIT_JOYSTICK) != 0) {
      error_ = SDL_GetError();
      return;
    }
    inited_ = true;
    SDL_VirtualJoystickDesc d;
    SDL_zero(d);  // SDL requires the unused fields zero
    d.version = SDL_VIRTUAL_JOYSTICK_DESC_VERSION;
    d.type = SDL_JOYSTICK_TYPE_GAMECONTROLLER;
    d.naxes = SDL_CONTROLLER_AXIS_MAX;
    d.nbuttons = SDL_CONTROLLER_BUTTON_DPAD_RIGHT + 1;
    d.name = name_.c_str();
    d.userdata = this;
    d.Rumble = [](void* self, Uint16 low, Uint16 high) -> int {
      auto* pad = static_cast<VirtualPad*>(self);
      pad->rumble_.low = low;
      pad->rumble_.high = high;
      ++pad->rumble_.calls;
      return 0;
    };
    device_index_ = SDL_JoystickAttachVirtualEx(&d);
    if (device_index_ < 0) {
      error_ = SDL_GetError();
      return;
    }
    // The values are set through an open joystick; this one is ours, the code under test opens
    // its own (SDL counts the opens of one device).
    joy_ = SDL_JoystickOpen(device_index_);
    if (joy_ == nullptr) {
      error_ = SDL_GetError();
      return;
    }
    instance_id_ = SDL_JoystickInstanceID(joy_);
  }

  ~VirtualPad() {
    detach();
    if (inited_) SDL_QuitSubSystem(SDL_INIT_GAMECONTROLLER | SDL_INIT_JOYSTICK);
  }

  VirtualPad(const VirtualPad&) = delete;
  VirtualPad& operator=(const VirtualPad&) = delete;

  /// Attached and open; error() says why not.
  bool ok() const noexcept { return joy_ != nullptr; }
  const std::string& error() const noexcept { return error_; }
  /// The device index to open it by (SDL_GameControllerOpen, Gamepad(index)).
  int device_index() const noexcept { return device_index_; }
  const std::string& name() const noexcept { return name_; }

  /// The value is seen by readers after SDL's next joystick update (SDL_PumpEvents,
  /// SDL_PollEvent, SDL_GameControllerUpdate).
  bool set_axis(SDL_GameControllerAxis axis, std::int16_t value) noexcept {
    return joy_ != nullptr && SDL_JoystickSetVirtualAxis(joy_, axis, value) == 0;
  }
  /// Button down (or up with down = false), seen after the next update as for set_axis.
  bool press(SDL_GameControllerButton button, bool down = true) noexcept {
    return joy_ != nullptr &&
           SDL_JoystickSetVirtualButton(joy_, button, down ? SDL_PRESSED : SDL_RELEASED) == 0;
  }

  RumbleSeen last_rumble() const noexcept { return rumble_; }

  /// Unplugs it (readers see SDL_CONTROLLERDEVICEREMOVED); the destructor does it too.
  void detach() noexcept {
    if (device_index_ < 0) return;
    // Device indices shift as devices come and go; ours is found again by its instance id.
    int index = instance_id_ < 0 ? device_index_ : -1;
    for (int i = 0; i < SDL_NumJoysticks() && index < 0; ++i) {
      if (SDL_JoystickGetDeviceInstanceID(i) == instance_id_) index = i;
    }
    if (joy_ != nullptr) SDL_JoystickClose(joy_);
    if (index >= 0) SDL_JoystickDetachVirtual(index);
    joy_ = nullptr;
    device_index_ = -1;
    instance_id_ = -1;
  }

 private:
  std::string name_;
  std::string error_;
  bool inited_ = false;
  int device_index_ = -1;
  SDL_JoystickID instance_id_ = -1;
  SDL_Joystick* joy_ = nullptr;
  RumbleSeen rumble_;
};

}  // namespace teleop::testing
