# A game controller as the operator's input device (SDL2's game controller API): the sticks as
# joint velocities, three buttons as engage, emergency stop and release, the rumble as a cue of
# the coupling torque. Debian's libsdl2-dev ships sdl2-config.cmake with the SDL2::SDL2 target.
find_package(SDL2 2.24 REQUIRED)  # 2.24: SDL_JoystickAttachVirtualEx, which the tests use
add_library(teleop_gamepad src/gamepad.cpp)
add_library(teleop::gamepad ALIAS teleop_gamepad)
target_include_directories(teleop_gamepad PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# SDL stays out of the public header, so users of the library need not see SDL's headers.
target_link_libraries(teleop_gamepad PRIVATE SDL2::SDL2 teleop::warnings)
