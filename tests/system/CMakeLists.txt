# System tests: the user's commands as real processes, their files read back (label "system").
include(GoogleTest)
add_executable(test_sim_cases test_sim_cases.cpp)
target_link_libraries(test_sim_cases PRIVATE teleop::test_support GTest::gtest_main teleop::warnings)
target_compile_definitions(test_sim_cases PRIVATE
  TELEOP_SIM_BIN="$<TARGET_FILE:teleop-sim>"
  TELEOP_BOUNDS_BIN="$<TARGET_FILE:teleop-bounds>"
  TELEOP_REPORT_BIN="$<TARGET_FILE:teleop-report>")
add_dependencies(test_sim_cases teleop-sim teleop-bounds teleop-report)
gtest_discover_tests(test_sim_cases DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS system TIMEOUT 300)
include(${CMAKE_CURRENT_SOURCE_DIR}/deploy_tests.cmake OPTIONAL)

# teleop-report on a networked run whose master ended early (recordings split from teleop-sim's)
# and on Case 3: warnings, the survivor's safety figures, event bands, the default title.
add_executable(test_report_cli test_report_cli.cpp)
target_link_libraries(test_report_cli PRIVATE teleop::test_support teleop::recording
                                               GTest::gtest_main teleop::warnings)
target_compile_definitions(test_report_cli PRIVATE
  TELEOP_SIM_BIN="$<TARGET_FILE:teleop-sim>"
  TELEOP_REPORT_BIN="$<TARGET_FILE:teleop-report>")
add_dependencies(test_report_cli teleop-sim teleop-report)
gtest_discover_tests(test_report_cli DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS system TIMEOUT 120)

add_executable(test_networked test_networked.cpp)
target_link_libraries(test_networked PRIVATE teleop::test_support GTest::gtest_main teleop::warnings)
target_compile_definitions(test_networked PRIVATE
  TELEOP_MASTER_BIN="$<TARGET_FILE:teleop-master>"
  TELEOP_SLAVE_BIN="$<TARGET_FILE:teleop-slave>"
  TELEOP_REPORT_BIN="$<TARGET_FILE:teleop-report>")
add_dependencies(test_networked teleop-master teleop-slave teleop-report)
gtest_discover_tests(test_networked DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS system TIMEOUT 200 RUN_SERIAL TRUE)

# --network FILE on teleop-sim and the sides (issue 10): applies, resolves, refuses, hashes.
add_executable(test_network_override test_network_override.cpp)
target_link_libraries(test_network_override PRIVATE teleop::test_support teleop::recording
                                                     GTest::gtest_main teleop::warnings)
target_compile_definitions(test_network_override PRIVATE
  TELEOP_SIM_BIN="$<TARGET_FILE:teleop-sim>"
  TELEOP_MASTER_BIN="$<TARGET_FILE:teleop-master>"
  TELEOP_SLAVE_BIN="$<TARGET_FILE:teleop-slave>")
add_dependencies(test_network_override teleop-sim teleop-master teleop-slave)
gtest_discover_tests(test_network_override DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS system TIMEOUT 200 RUN_SERIAL TRUE)

# deploy/profiles/*.xml against the QoS the endpoint sets (issue 10): Fast DDS loads the XML.
add_executable(test_profiles test_profiles.cpp)
target_link_libraries(test_profiles PRIVATE teleop::runtime teleop::transport teleop::config
                                            teleop::test_support fastrtps GTest::gtest_main
                                            teleop::warnings)
# session.hpp (runtime::endpoint_options, the sides' own wiring) is a private runtime header.
target_include_directories(test_profiles PRIVATE ${PROJECT_SOURCE_DIR}/common/runtime/src)
gtest_discover_tests(test_profiles DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS system TIMEOUT 120 RUN_SERIAL TRUE)

add_executable(test_faults test_faults.cpp)
target_link_libraries(test_faults PRIVATE teleop::test_support teleop::recording GTest::gtest_main
                                          teleop::warnings)
target_compile_definitions(test_faults PRIVATE
  TELEOP_MASTER_BIN="$<TARGET_FILE:teleop-master>"
  TELEOP_SLAVE_BIN="$<TARGET_FILE:teleop-slave>"
  TELEOP_REPORT_BIN="$<TARGET_FILE:teleop-report>")
add_dependencies(test_faults teleop-master teleop-slave teleop-report)
gtest_discover_tests(test_faults DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS system TIMEOUT 200 RUN_SERIAL TRUE)

# An unauthenticated participant that forges and mutates samples (issue 9), and the tests that
# run it against a real pair; also a peer's clean exit and the survivor's hold.
add_executable(teleop-intruder teleop_intruder.cpp)
target_link_libraries(teleop-intruder PRIVATE teleop::idl teleop::test_support fastrtps CLI11::CLI11 teleop::warnings)
add_executable(test_hostile test_hostile.cpp)
target_link_libraries(test_hostile PRIVATE teleop::test_support teleop::recording GTest::gtest_main
                                           teleop::warnings)
target_compile_definitions(test_hostile PRIVATE
  TELEOP_MASTER_BIN="$<TARGET_FILE:teleop-master>"
  TELEOP_SLAVE_BIN="$<TARGET_FILE:teleop-slave>"
  TELEOP_INTRUDER_BIN="$<TARGET_FILE:teleop-intruder>")
add_dependencies(test_hostile teleop-master teleop-slave teleop-intruder)
gtest_discover_tests(test_hostile DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS system TIMEOUT 200 RUN_SERIAL TRUE)

# teleop-monitor (issue 12): a test client of its HTTP / WebSocket server, and the runs that use
# it. monitor_live: the monitor started before a real Case 1 pair on loopback; "no data", then
# five reading clients and one that stops reading (the five keep the frame rate, the monitor
# drops for the stalled one), the frames' q_s against the slave's recording at the same step,
# kill -9 of the master and its restart (the slave's hold and the rejoin seen through the
# monitor), SIGTERM (exit 0). monitor_browser: headless Chromium loads the page during such a run,
# its hook (#teleop-state, #teleop-history) against the recording, screenshots of the running
# pair and of the hold (docs/img/ with MONITOR_SCREENSHOTS=DIR). monitor_secured: with
# DDS-Security, the 'monitor' identity reads the pair, a monitor without credentials sees nothing.
# About 35, 40 and 20 s.
add_executable(teleop-ws-probe teleop_ws_probe.cpp)
target_link_libraries(teleop-ws-probe PRIVATE teleop::core teleop::recording Boost::headers
                                              Threads::Threads CLI11::CLI11 teleop::warnings)
foreach(kind live browser secured)
  add_test(NAME monitor_${kind}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/monitor_test.sh ${kind} ${PROJECT_BINARY_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/monitor_${kind})
  set_tests_properties(monitor_${kind} PROPERTIES
    LABELS system TIMEOUT 150 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
    REQUIRED_FILES "$<TARGET_FILE:teleop-master>;$<TARGET_FILE:teleop-slave>;$<TARGET_FILE:teleop-monitor>;$<TARGET_FILE:teleop-ws-probe>")
endforeach()
