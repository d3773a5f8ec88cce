# Tests: unit/, integration/, system/ (CTest labels), bench/ (Google Benchmark, not pass/fail).
add_subdirectory(support)
add_subdirectory(unit)
add_subdirectory(integration)
add_subdirectory(system)
add_subdirectory(stress)
if(TELEOP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
