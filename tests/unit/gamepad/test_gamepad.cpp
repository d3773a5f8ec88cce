// teleop_gamepad: the sticks' integration and the rumble's amplitude by hand-worked values; the
// Gamepad against SDL's virtual game controller (opening, the left stick with its deadzone, the
// three buttons as edges, the rumble the device is asked for, hot plug).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "teleop/gamepad/gamepad.hpp"
#include "virtual_pad.hpp"

namespace teleop::gamepad {
namespace {

using teleop::testing::VirtualPad;

TEST(GamepadMapping, DeadzoneZeroInsideRescaledOutside) {
  EXPECT_EQ(apply_deadzone(0.05, 0.1), 0.0);
  EXPECT_EQ(apply_deadzone(-0.1, 0.1), 0.0);
  // (0.55 - 0.1) / 0.9 = 0.5
  EXPECT_NEAR(apply_deadzone(0.55, 0.1), 0.5, 1e-12);
  EXPECT_NEAR(apply_deadzone(-0.55, 0.1), -0.5, 1e-12);
  EXPECT_EQ(apply_deadzone(1.0, 0.1), 1.0);
  EXPECT_EQ(apply_deadzone(-1.2, 0.1), -1.0);  // SDL's -32768 / 32767 is a little past -1
  EXPECT_EQ(apply_deadzone(std::nan(""), 0.1), 0.0);
  EXPECT_EQ(apply_deadzone(0.3, 0.0), 0.3);
}

TEST(GamepadMapping, IntegrateFourJointsFromFourAxes) {
  PadState s;
  s.axes = {0.5, -1.0, 0.25, 0.0};
  const Mapping m{2.0, 0.1};
  double q[6] = {1.0, 1.0, 1.0, 1.0, 7.0, 8.0};
  integrate(s, m, 0.01, q, 6);
  // dq = speed * axis * dt: 2 * 0.5 * 0.01 = 0.01, 2 * -1 * 0.01 = -0.02, 2 * 0.25 * 0.01 = 0.005
  EXPECT_DOUBLE_EQ(q[0], 1.01);
  EXPECT_DOUBLE_EQ(q[1], 0.98);
  EXPECT_DOUBLE_EQ(q[2], 1.005);
  EXPECT_DOUBLE_EQ(q[3], 1.0);
  EXPECT_EQ(q[4], 7.0);  // beyond the four axes: untouched
  EXPECT_EQ(q[5], 8.0);
}

TEST(GamepadMapping, IntegrateFewerJointsThanAxesAndBadInputs) {
  PadState s;
  s.axes = {1.0, 1.0, 1.0, 1.0};
  double q[2] = {0.0, 0.0};
  integrate(s, Mapping{}, 0.5, q, 2);  // 1 rad/s * 1 * 0.5 s
  EXPECT_DOUBLE_EQ(q[0], 0.5);
  EXPECT_DOUBLE_EQ(q[1], 0.5);
  integrate(s, Mapping{}, -0.1, q, 2);
  integrate(s, Mapping{}, std::numeric_limits<double>::infinity(), q, 2);
  integrate(s, Mapping{}, std::nan(""), q, 2);
  integrate(s, Mapping{}, 0.1, q, 0);
  integrate(s, Mapping{}, 0.1, nullptr, 2);
  EXPECT_DOUBLE_EQ(q[0], 0.5);
  EXPECT_DOUBLE_EQ(q[1], 0.5);
}

TEST(GamepadMapping, RumbleAmplitude) {
  EXPECT_DOUBLE_EQ(rumble_amplitude(2.5, 10.0), 0.25);
  EXPECT_DOUBLE_EQ(rumble_amplitude(-5.0, 10.0), 0.5);  // a magnitude: the sign does not matter
  EXPECT_DOUBLE_EQ(rumble_amplitude(30.0, 10.0), 1.0);
  EXPECT_DOUBLE_EQ(rumble_amplitude(0.0, 10.0), 0.0);
  EXPECT_DOUBLE_EQ(rumble_amplitude(1.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(rumble_amplitude(std::nan(""), 10.0), 0.0);
  EXPECT_DOUBLE_EQ(rumble_amplitude(1.0, std::numeric_limits<double>::infinity()), 0.0);
}

TEST(GamepadVirtual, OpensTheVirtualControllerAndReadsTheLeftStick) {
  VirtualPad pad;
  ASSERT_TRUE(pad.ok()) << pad.error();
  Gamepad gp(pad.device_index());
  EXPECT_EQ(gp.name(), pad.name());
  PadState s = gp.poll();
  ASSERT_TRUE(s.connected);
  EXPECT_EQ(s.axes[0], 0.0);

  // 16384 / 32767 = 0.500015..., after the 0.1 deadzone (0.500015 - 0.1) / 0.9 = 0.444462...
  ASSERT_TRUE(pad.set_axis(SDL_CONTROLLER_AXIS_LEFTX, 16384));
  s = gp.poll(0.1);
  EXPECT_NEAR(s.axes[0], (16384.0 / 32767.0 - 0.1) / 0.9, 1e-9);
  EXPECT_EQ(s.axes[1], 0.0);
  EXPECT_EQ(s.axes[2], 0.0);

  // Inside the deadzone: 3000 / 32767 = 0.09 < 0.1.
  ASSERT_TRUE(pad.set_axis(SDL_CONTROLLER_AXIS_LEFTX, 3000));
  EXPECT_EQ(gp.poll(0.1).axes[0], 0.0);

  // SDL's y is positive down; the pad's is positive up. Full travel both ways is +-1.
  ASSERT_TRUE(pad.set_axis(SDL_CONTROLLER_AXIS_LEFTY, -32768));
  ASSERT_TRUE(pad.set_axis(SDL_CONTROLLER_AXIS_RIGHTX, 32767));
  ASSERT_TRUE(pad.set_axis(SDL_CONTROLLER_AXIS_RIGHTY, 32767));
  s = gp.poll(0.1);
  EXPECT_EQ(s.axes[1], 1.0);
  EXPECT_EQ(s.axes[2], 1.0);
  EXPECT_EQ(s.axes[3], -1.0);
}

TEST(GamepadVirtual, ButtonsGiveOneEdgePerPress) {
  VirtualPad pad;
  ASSERT_TRUE(pad.ok()) << pad.error();
  Gamepad gp(pad.device_index());
  ASSERT_TRUE(gp.poll().connected);

  ASSERT_TRUE(pad.press(SDL_CONTROLLER_BUTTON_A));
  PadState s = gp.poll();
  EXPECT_TRUE(s.engage_pressed);
  EXPECT_FALSE(s.stop_pressed);
  EXPECT_FALSE(s.release_pressed);
  // Held: no second edge.
  s = gp.poll();
  EXPECT_FALSE(s.engage_pressed);
  ASSERT_TRUE(pad.press(SDL_CONTROLLER_BUTTON_A, false));
  EXPECT_FALSE(gp.poll().engage_pressed);  // the release is no press

  ASSERT_TRUE(pad.press(SDL_CONTROLLER_BUTTON_B));
  s = gp.poll();
  EXPECT_TRUE(s.stop_pressed);
  EXPECT_FALSE(s.engage_pressed);
  EXPECT_FALSE(s.release_pressed);
  ASSERT_TRUE(pad.press(SDL_CONTROLLER_BUTTON_B, false));

  ASSERT_TRUE(pad.press(SDL_CONTROLLER_BUTTON_BACK));
  s = gp.poll();
  EXPECT_TRUE(s.release_pressed);
  EXPECT_FALSE(s.stop_pressed);
  ASSERT_TRUE(pad.press(SDL_CONTROLLER_BUTTON_BACK, false));

  // Another button (X) is none of the three.
  ASSERT_TRUE(pad.press(SDL_CONTROLLER_BUTTON_X));
  s = gp.poll();
  EXPECT_FALSE(s.engage_pressed || s.stop_pressed || s.release_pressed);

  // A press after a release is a new edge.
  ASSERT_TRUE(pad.press(SDL_CONTROLLER_BUTTON_A));
  EXPECT_TRUE(gp.poll().engage_pressed);
  ASSERT_TRUE(pad.press(SDL_CONTROLLER_BUTTON_A, false));
  EXPECT_FALSE(gp.poll().engage_pressed);
  ASSERT_TRUE(pad.press(SDL_CONTROLLER_BUTTON_A));
  EXPECT_TRUE(gp.poll().engage_pressed);
}

TEST(GamepadVirtual, RumbleReachesTheDeviceAtHalfAmplitude) {
  VirtualPad pad;
  ASSERT_TRUE(pad.ok()) << pad.error();
  Gamepad gp(pad.device_index());
  ASSERT_TRUE(gp.poll().connected);
  ASSERT_TRUE(gp.rumble(0.5, 100));
  // Called before SDL_GameControllerRumble returns: no poll needed.
  const auto r = pad.last_rumble();
  EXPECT_EQ(r.calls, 1);
  EXPECT_NEAR(r.low, 0x7FFF, 1);
  EXPECT_NEAR(r.high, 0x7FFF, 1);
  ASSERT_TRUE(gp.rumble(2.0, 100));  // clamped to full
  EXPECT_EQ(pad.last_rumble().low, 0xFFFF);
  EXPECT_EQ(pad.last_rumble().high, 0xFFFF);
}

TEST(GamepadVirtual, NoControllerThenHotPlugThenUnplug) {
  Gamepad gp;
  if (gp.poll().connected) GTEST_SKIP() << "a real controller is attached: " << gp.name();
  EXPECT_EQ(gp.name(), "");
  EXPECT_FALSE(gp.rumble(0.5, 100));
  {
    VirtualPad pad("teleop hot plugged pad");
    ASSERT_TRUE(pad.ok()) << pad.error();
    const PadState s = gp.poll();
    EXPECT_TRUE(s.connected);
    EXPECT_EQ(gp.name(), pad.name());
    // A stop pressed just before the pad is pulled is still reported.
    ASSERT_TRUE(pad.press(SDL_CONTROLLER_BUTTON_B));
    SDL_PumpEvents();  // the press's event is queued at the update; the removal comes after it
    pad.detach();
    const PadState gone = gp.poll();
    EXPECT_FALSE(gone.connected);
    EXPECT_TRUE(gone.stop_pressed);
    EXPECT_EQ(gp.name(), "");
  }
  // Plugged in again: opened again.
  VirtualPad again("teleop pad plugged again");
  ASSERT_TRUE(again.ok()) << again.error();
  EXPECT_TRUE(gp.poll().connected);
  EXPECT_EQ(gp.name(), again.name());
}

}  // namespace
}  // namespace teleop::gamepad
