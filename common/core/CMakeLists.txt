configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/teleop/core/version.hpp @ONLY)
add_library(teleop_core src/validation.cpp)
add_library(teleop::core ALIAS teleop_core)
target_include_directories(teleop_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                              ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(teleop_core PUBLIC Eigen3::Eigen PRIVATE teleop::warnings)
