# Test helpers: JSON reader, allocation counter, paths to the project's files.
add_library(teleop_test_support INTERFACE)
add_library(teleop::test_support ALIAS teleop_test_support)
target_include_directories(teleop_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(teleop_test_support INTERFACE teleop::core)
target_compile_definitions(teleop_test_support INTERFACE
  TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" TELEOP_BINARY_DIR="${PROJECT_BINARY_DIR}")

# Linked only into the no-allocation test binaries (it replaces global operator new).
add_library(teleop_alloc_counter STATIC alloc_counter.cpp)
add_library(teleop::alloc_counter ALIAS teleop_alloc_counter)
target_include_directories(teleop_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
