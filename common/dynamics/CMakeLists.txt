# Header-only plant models; links only core and Eigen.
add_library(teleop_dynamics INTERFACE)
add_library(teleop::dynamics ALIAS teleop_dynamics)
target_include_directories(teleop_dynamics INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_dynamics INTERFACE teleop::core Eigen3::Eigen)
