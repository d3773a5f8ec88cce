# Deployment system tests (docs/design.md#deployment, docs/design.md#tests), label "system".
# Included from tests/system/CMakeLists.txt.
#
# compose_config_valid: deploy/docker/docker-compose.yml passes `docker-compose config` (no engine
#   needed) and describes master and slave with static addresses, each one's --interface its own
#   address and --peer the other's. Skips (77) where docker-compose is not installed.
# netns_two_hosts: deploy/netns/run-pair.sh runs the two sides in two network namespaces joined
#   by a veth pair, Case 1 for 20 s; teleop-report merges the run; bounded, rms_error_late_rad,
#   the samples received and the veth counters are checked. Root only: skips (77) otherwise.
#   It runs alone (RUN_SERIAL): two 1 kHz loops already fill this 2-core machine.
# netns_two_hosts_secured: the same with DDS-Security (NETNS_SECURED=1: make-pki.sh credentials,
#   --security-dir on both sides).
# compose_demo (docs/compose.md): deploy/compose-demo.sh builds the image (layer cache: seconds when
#   nothing changed, the compile when the sources did, the package layer once), runs master and
#   slave as two containers on an internal bridge for 20 s and teleop-report in a container;
#   bounded, rms_error_late_rad, delay_est_error_ms p99, datagrams and interface counters, the
#   files' owner, nothing left. Root or a running engine: skips (77) with the reason otherwise.
#   An engine it started is stopped at its end. Alone (RUN_SERIAL), as the netns pair.
# compose_faults: the same pair, 20 s, with docker kill -s KILL of the slave's container at
#   t = 5 s and its restart (the master holds, the slave rejoins), then a 4 s partition of the
#   slave (docker network disconnect / connect: both hold and resume).
add_test(NAME compose_config_valid
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_compose.sh
          ${PROJECT_SOURCE_DIR}/deploy/docker/docker-compose.yml)
set_tests_properties(compose_config_valid PROPERTIES
  LABELS system TIMEOUT 60 SKIP_RETURN_CODE 77)

# One run-pair.sh system test; `secured` 1 sets NETNS_SECURED for netns_pair_test.sh.
function(teleop_netns_test name secured)
  add_test(NAME ${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns_pair_test.sh
            ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/${name}
            $<TARGET_FILE:teleop-report>)
  set_tests_properties(${name} PROPERTIES
    LABELS system TIMEOUT 300 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
    ENVIRONMENT "RUN_PAIR_TIMEOUT=200;NETNS_SECURED=${secured}"
    # What run-pair.sh runs: ${PROJECT_BINARY_DIR}/master/teleop-master and slave/teleop-slave.
    REQUIRED_FILES "$<TARGET_FILE:teleop-master>;$<TARGET_FILE:teleop-slave>")
endfunction()
teleop_netns_test(netns_two_hosts 0)
teleop_netns_test(netns_two_hosts_secured 1)

# pair_lib_sigint: a script that starts a pair through deploy/lib/pair.sh, SIGINT in the middle of
#   the run: it exits 130, both sides are gone, their files are complete (side.json, metrics.json,
#   recordings with footers). soak_sigint: the same for tests/stress/soak.sh. netns_pair_sigint:
#   the same for deploy/netns/run-pair.sh, which also writes netns.txt with what it had (root only).
#   (tests/system/pair_sigint_test.sh; about 10 s each.)
foreach(kind lib soak netns)
  if(kind STREQUAL "lib")
    set(name pair_lib_sigint)
  elseif(kind STREQUAL "netns")
    set(name netns_pair_sigint)
  else()
    set(name soak_sigint)
  endif()
  add_test(NAME ${name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pair_sigint_test.sh ${kind}
            ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/${name})
  set_tests_properties(${name} PROPERTIES
    LABELS system TIMEOUT 180 RUN_SERIAL TRUE SKIP_RETURN_CODE 77
    REQUIRED_FILES "$<TARGET_FILE:teleop-master>;$<TARGET_FILE:teleop-slave>;$<TARGET_FILE:teleop-report>")
endforeach()

# demo_script: deploy/demo.sh (make demo's run) on Case 3 for 6 s from the checkout's top
#   directory: no "does not load" / "not marked", the passive contact listed in report.md for the
#   networked run and its replay (whose trace_file is relative to its own file), the last line
#   the comparison in words, the live page's address before the run and among the last lines
#   (tests/system/demo_test.sh; about 25 s).
add_test(NAME demo_script
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.sh
          ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/demo_script)
set_tests_properties(demo_script PROPERTIES
  LABELS system TIMEOUT 180 RUN_SERIAL TRUE
  REQUIRED_FILES "$<TARGET_FILE:teleop-master>;$<TARGET_FILE:teleop-slave>;$<TARGET_FILE:teleop-sim>;$<TARGET_FILE:teleop-report>;$<TARGET_FILE:teleop-compare>")

add_test(NAME compose_demo
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compose_demo_test.sh ${CMAKE_CURRENT_BINARY_DIR}/compose_demo)
set_tests_properties(compose_demo PROPERTIES
  LABELS "system;docker" TIMEOUT 2400 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
add_test(NAME compose_faults
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compose_faults_test.sh ${CMAKE_CURRENT_BINARY_DIR}/compose_faults)
set_tests_properties(compose_faults PROPERTIES
  LABELS "system;docker" TIMEOUT 2400 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
