# teleop_gamepad: the pure mapping by hand-worked values, and the Gamepad class against SDL's
# virtual game controller (tests/support/virtual_pad.hpp): no device, no display.
find_package(SDL2 2.24 REQUIRED)  # the imported target is per directory: common/gamepad's is not seen here
teleop_add_gtest(test_gamepad LABEL unit TIMEOUT 30
  SOURCES test_gamepad.cpp
  LIBS teleop::gamepad SDL2::SDL2)
