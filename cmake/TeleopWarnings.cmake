# teleop::warnings: the warning flags of our own targets (never global flags).
add_library(teleop_warnings INTERFACE)
add_library(teleop::warnings ALIAS teleop_warnings)
target_compile_options(teleop_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
