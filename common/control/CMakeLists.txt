# Controllers (AFTC, FTC) and the settling-time bounds. Links only core, dynamics and Eigen
# (Boost.Math headers for the hypergeometric cross-check are header-only math, no I/O).
add_library(teleop_control src/params.cpp src/bounds.cpp)
add_library(teleop::control ALIAS teleop_control)
target_include_directories(teleop_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_control PUBLIC teleop::core teleop::dynamics Eigen3::Eigen
                                     PRIVATE teleop::warnings)
