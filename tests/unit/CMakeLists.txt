# Unit tests (label "unit"), one binary per library.
include(GoogleTest)

# teleop_add_gtest(<name> LABEL <label> SOURCES ... LIBS ... [TIMEOUT s])
function(teleop_add_gtest name)
  cmake_parse_arguments(T "" "LABEL;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 60)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} teleop::test_support GTest::gtest_main
                                        teleop::warnings)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS ${T_LABEL} TIMEOUT ${T_TIMEOUT})
endfunction()

teleop_add_gtest(test_core LABEL unit
  SOURCES core/test_core.cpp
  LIBS teleop::core Threads::Threads)
teleop_add_gtest(test_dynamics LABEL unit
  SOURCES dynamics/test_planar_arm.cpp dynamics/test_plant.cpp
  LIBS teleop::dynamics)
teleop_add_gtest(test_control LABEL unit
  SOURCES control/test_aftc.cpp control/test_ftc.cpp control/test_bounds.cpp
          control/test_laws.cpp control/test_supervisor.cpp
  LIBS teleop::control Boost::headers)
teleop_add_gtest(test_no_alloc LABEL unit
  SOURCES control/test_no_alloc.cpp
  LIBS teleop::control teleop::dynamics teleop::sim teleop::netem_models teleop::alloc_counter)
teleop_add_gtest(test_netem_models LABEL unit
  SOURCES netem/test_delay_model.cpp
  LIBS teleop::netem_models)
teleop_add_gtest(test_config LABEL unit
  SOURCES config/test_scenario.cpp config/test_fuzz_loaders.cpp config/test_watchdog_age.cpp
  LIBS teleop::config)
teleop_add_gtest(test_sim LABEL unit
  SOURCES sim/test_channel.cpp sim/test_wiring.cpp sim/test_outputs.cpp
  LIBS teleop::sim teleop::recording)
# Each law's property over whole simulated runs of Case 1 (docs/controllers/).
teleop_add_gtest(test_laws_sim LABEL unit TIMEOUT 300
  SOURCES sim/test_laws_sim.cpp
  LIBS teleop::sim teleop::recording teleop::config)
teleop_add_gtest(test_metrics LABEL unit
  SOURCES metrics/test_metrics.cpp metrics/test_merge.cpp metrics/test_rt_floor.cpp
  LIBS teleop::metrics)
teleop_add_gtest(test_recording LABEL unit
  SOURCES recording/test_recording.cpp
  LIBS teleop::recording teleop::mcap teleop::channels)
find_package(ZLIB REQUIRED)  # test_report reads the PNGs back (zlib comes with libprotobuf-dev)
teleop_add_gtest(test_report LABEL unit
  SOURCES report/test_report.cpp
  LIBS teleop::report ZLIB::ZLIB)
teleop_add_gtest(test_link LABEL unit
  SOURCES netem/test_link.cpp
  LIBS teleop::netem_models teleop::alloc_counter)
# --seed at the level it acts: the loaded scenario, sim::apply_seed, the links the simulator builds.
teleop_add_gtest(test_link_seed LABEL unit
  SOURCES netem/test_seed.cpp
  LIBS teleop::sim teleop::config teleop::netem_models)
teleop_add_gtest(test_rtps_inspect LABEL unit
  SOURCES netem/test_rtps_inspect.cpp
  LIBS teleop::netem)
teleop_add_gtest(test_clock_sync LABEL unit
  SOURCES transport/test_clock_sync.cpp transport/test_sample.cpp
  LIBS teleop::transport teleop::alloc_counter)
# The tick's own sources are built into the test with EIGEN_RUNTIME_NO_MALLOC and a counting
# eigen_assert, so that an Eigen heap allocation in the tick fails the test in a Release build.
teleop_add_gtest(test_runtime_no_alloc LABEL unit
  SOURCES runtime/test_side_tick_no_alloc.cpp ${PROJECT_SOURCE_DIR}/common/runtime/src/side_tick.cpp
          ${PROJECT_SOURCE_DIR}/common/side/src/side_step.cpp
  LIBS teleop::transport teleop::config teleop::control teleop::dynamics teleop::scenario
       teleop::step_record teleop::alloc_counter)
target_include_directories(test_runtime_no_alloc PRIVATE ${PROJECT_SOURCE_DIR}/common/runtime/include
                                                         ${PROJECT_SOURCE_DIR}/common/side/include)
target_compile_definitions(test_runtime_no_alloc PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(test_runtime_no_alloc PRIVATE
  -include ${PROJECT_SOURCE_DIR}/tests/support/eigen_no_malloc.hpp)
teleop_add_gtest(test_monitor LABEL unit
  SOURCES monitor/test_monitor.cpp monitor/test_foxglove.cpp
  LIBS teleop::monitor teleop::channels)
# The one JSON writer and the one CSV reader of common/core.
target_sources(test_core PRIVATE core/test_json_writer.cpp)
target_sources(test_core PRIVATE core/test_csv.cpp)
# control/test_bounds.cpp tests the offline bounds of common/analysis.
target_link_libraries(test_control PRIVATE teleop::analysis)
teleop_add_gtest(test_scenario_external LABEL unit
  SOURCES scenario/test_external.cpp scenario/test_console.cpp
  LIBS teleop::scenario teleop::config teleop::dynamics)
# docs/scenario.md against the schema's descriptor: a row for every field, no row for a field the
# schema does not have, the schema's defaults (the generated scenario.pb.h is teleop_config's).
teleop_add_gtest(test_scenario_doc LABEL unit
  SOURCES config/test_scenario_doc.cpp
  LIBS teleop::config protobuf::libprotobuf)
target_include_directories(test_scenario_doc SYSTEM PRIVATE ${PROJECT_BINARY_DIR}/common/config)
# The MCAP writer and reader of common/mcap; zlib's crc32 is the independent CRC.
teleop_add_gtest(test_mcap LABEL unit TIMEOUT 120
  SOURCES mcap/test_mcap.cpp
  LIBS teleop::mcap ZLIB::ZLIB)
# The channel definitions shared by the recorder and the live monitor (common/channels).
teleop_add_gtest(test_channels LABEL unit
  SOURCES channels/test_channels.cpp
  LIBS teleop::channels)
add_subdirectory(gamepad)
