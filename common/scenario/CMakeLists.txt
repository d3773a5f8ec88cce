# Operator and environment torques of the cases (header-only).
add_library(teleop_scenario INTERFACE)
add_library(teleop::scenario ALIAS teleop_scenario)
target_include_directories(teleop_scenario INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_scenario INTERFACE teleop::config teleop::dynamics)
