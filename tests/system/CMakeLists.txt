# System tests: the user's commands as real processes, their files read back (label "system").
include(GoogleTest)

# teleop_system_test(NAME TIMEOUT SECONDS [SERIAL] [LIBS lib...] [BINS target...]): the gtest
# executable NAME from NAME.cpp, linked with the test support, LIBS and gtest_main; each BINS
# target built first and its path given as TELEOP_<X>_BIN (teleop-master: TELEOP_MASTER_BIN);
# its tests listed when they run (PRE_TEST), label "system", each with TIMEOUT, and one at a
# time with SERIAL (the networked pairs: two 1 kHz loops already fill a 2-core machine).
function(teleop_system_test name)
  cmake_parse_arguments(ARG "SERIAL" "TIMEOUT" "LIBS;BINS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE teleop::test_support ${ARG_LIBS} GTest::gtest_main
                                         teleop::warnings)
  foreach(bin IN LISTS ARG_BINS)
    string(REPLACE "teleop-" "" short ${bin})
    string(TOUPPER ${short} upper)
    target_compile_definitions(${name} PRIVATE TELEOP_${upper}_BIN="$<TARGET_FILE:${bin}>")
  endforeach()
  if(ARG_BINS)
    add_dependencies(${name} ${ARG_BINS})
  endif()
  set(props LABELS system TIMEOUT ${ARG_TIMEOUT})
  if(ARG_SERIAL)
    list(APPEND props RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES ${props})
endfunction()

# teleop-sim's cases, determinism, bad input, teleop-bounds and teleop-report on its runs.
teleop_system_test(test_sim_cases TIMEOUT 300 LIBS teleop::recording
                   BINS teleop-sim teleop-bounds teleop-report)
include(${CMAKE_CURRENT_SOURCE_DIR}/deploy_tests.cmake OPTIONAL)

# teleop-report on a networked run whose master ended early (recordings split from teleop-sim's)
# and on Case 3: warnings, the survivor's safety figures, event bands, the default title; where
# the windows come from (the recording's header, an older recording's text); teleop-compare.
teleop_system_test(test_report_cli TIMEOUT 120 LIBS teleop::recording
  BINS teleop-sim teleop-report teleop-compare)

# The pair on loopback through the shim: Case 1, the clock offset, DDS-Security, long delays,
# figures without data, refusals and bad command lines.
teleop_system_test(test_networked TIMEOUT 200 SERIAL
  BINS teleop-master teleop-slave teleop-report)

# --network FILE on teleop-sim and the sides: applies, resolves, refuses, hashes; a pair given
# a relative trace reported with its scenario's windows.
teleop_system_test(test_network_override TIMEOUT 200 SERIAL LIBS teleop::recording
  BINS teleop-sim teleop-master teleop-slave teleop-report)

# teleop-sim --operator-from: a pair driven 15 s by a scripted console (a ConsoleWriter in the
# test), its master's console input replayed with the same law and the run's packet delays
# (within the demo's replay tolerance) and with P+d (another trajectory); the refusals. About 60 s.
teleop_system_test(test_operator_replay TIMEOUT 300 SERIAL LIBS teleop::recording teleop::transport
  BINS teleop-sim teleop-master teleop-slave)

# P+d, wave variables and TDPA as two processes through the shims; different laws refuse.
teleop_system_test(test_laws_pair TIMEOUT 200 SERIAL LIBS teleop::recording
  BINS teleop-master teleop-slave)

# deploy/profiles/*.xml against the QoS the endpoint sets: Fast DDS loads the XML.
teleop_system_test(test_profiles TIMEOUT 120 SERIAL
  LIBS teleop::runtime teleop::transport teleop::config fastrtps)
# session.hpp (runtime::endpoint_options, the sides' own wiring) is a private runtime header.
target_include_directories(test_profiles PRIVATE ${PROJECT_SOURCE_DIR}/common/runtime/src)

# kill -9 and restart of either side, heavy loss with outages, SIGKILL and SIGTERM against the
# recording.
teleop_system_test(test_faults TIMEOUT 200 SERIAL LIBS teleop::recording
  BINS teleop-master teleop-slave teleop-report)

# An unauthenticated participant that forges and mutates samples, and the tests that run it
# against a real pair; also a peer's clean exit and the survivor's hold.
add_executable(teleop-intruder teleop_intruder.cpp)
target_link_libraries(teleop-intruder PRIVATE teleop::idl teleop::test_support fastrtps CLI11::CLI11 teleop::warnings)
teleop_system_test(test_hostile TIMEOUT 200 SERIAL LIBS teleop::recording
  BINS teleop-master teleop-slave teleop-intruder)

# teleop-monitor (docs/monitor.md): a test client of its HTTP / WebSocket server, and the runs that use
# it. monitor_live: the monitor started before a real Case 1 pair on loopback; "no data", then
# five reading clients and one that stops reading (the five keep the frame rate, the monitor
# drops for the stalled one), the frames' q_s against the slave's recording at the same step,
# kill -9 of the master and its restart (the slave's hold and the rejoin seen through the
# monitor), SIGTERM (exit 0). monitor_browser: headless Chromium loads the page during such a run,
# its hook (#teleop-state, #teleop-history) against the recording, screenshots of the running
# pair and of the hold (the hold's into docs/img/ with MONITOR_SCREENSHOTS=DIR). monitor_secured: with
# DDS-Security, the 'monitor' identity reads the pair, a monitor without credentials sees nothing.
# monitor_late: Case 1 and the 3-DOF experiment, a client (and the page in Chromium) connecting at
# t = 12 s gets the last 10 s first; each side's link lengths; lost 0 vs superseded > 0; no clock
# offset in assume_synchronized mode; screenshots (MONITOR_SCREENSHOTS=DIR); then a lossy forward
# link: lost > 0 there, 0 backward, nothing superseded, the offset shown in estimate mode.
# About 35, 40, 20, 90 s.
add_executable(teleop-ws-probe teleop_ws_probe.cpp)
target_link_libraries(teleop-ws-probe PRIVATE teleop::core teleop::recording Boost::headers
                                              Threads::Threads CLI11::CLI11 teleop::warnings)
foreach(kind live browser secured late)
  add_test(NAME monitor_${kind}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/monitor_test.sh ${kind} ${PROJECT_BINARY_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/monitor_${kind})
  set_tests_properties(monitor_${kind} PROPERTIES
    LABELS system TIMEOUT 150 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
    REQUIRED_FILES "$<TARGET_FILE:teleop-master>;$<TARGET_FILE:teleop-slave>;$<TARGET_FILE:teleop-monitor>;$<TARGET_FILE:teleop-ws-probe>")
endforeach()
set_tests_properties(monitor_late PROPERTIES TIMEOUT 240)  # three pairs

# The operator at a console: teleop-console's script drives a pair; the stale input's fade, the
# emergency stop on both sides and the engage without a jump, ten trials each.
teleop_system_test(test_operator TIMEOUT 240 SERIAL LIBS teleop::recording teleop::scenario
  BINS teleop-master teleop-slave teleop-console)

# A game controller drives the master: SDL's virtual controller read by the console's own code in
# the test process, the pair as processes; the stick's motion in both recordings, the rumble.
find_package(SDL2 2.24 REQUIRED)
teleop_system_test(test_console_pad TIMEOUT 120 SERIAL
  LIBS teleop::recording teleop::console SDL2::SDL2
  BINS teleop-master teleop-slave)

# monitor_drive: headless Chromium drives the master through teleop-monitor --drive's page
# (DevTools pointer input: the controls taken, engaged, the end effector dragged along a path and
# held): the master's last console input is the page's final reference, the master follows the
# reference and the slave the master under the paper's jitter, from both recordings. About 60 s.
add_test(NAME monitor_drive
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/monitor_drive_test.sh ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/monitor_drive)
set_tests_properties(monitor_drive PROPERTIES
  LABELS system TIMEOUT 300 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
  REQUIRED_FILES "$<TARGET_FILE:teleop-master>;$<TARGET_FILE:teleop-slave>;$<TARGET_FILE:teleop-monitor>;$<TARGET_FILE:teleop-ws-probe>;$<TARGET_FILE:teleop-report>")
