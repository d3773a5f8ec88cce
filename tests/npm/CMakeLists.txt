# Our MCAP files read by npm's MCAP readers (label "integration"): teleop-mcap-npm-writer writes a
# file of recording.proto messages, run_mcap_npm.sh installs @mcap/core, @mcap/nodejs and
# protobufjs into the build tree (once) and reads it with node; skipped (77) without npm or its
# registry.
add_executable(teleop-mcap-npm-writer mcap_npm_writer.cpp)
target_link_libraries(teleop-mcap-npm-writer PRIVATE teleop::mcap teleop::recording teleop::warnings)
# recording.pb.h is generated into teleop_recording's binary directory.
target_include_directories(teleop-mcap-npm-writer SYSTEM PRIVATE ${PROJECT_BINARY_DIR}/common/recording)
add_test(NAME mcap_npm
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_mcap_npm.sh $<TARGET_FILE:teleop-mcap-npm-writer>
          ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(mcap_npm PROPERTIES LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77)
# Every kind of recording the project writes (teleop-sim's Case 1 and 3-DOF, a copy cut inside a
# chunk, a networked pair's complete master and its SIGKILLed slave) read by npm's @mcap/core and
# protobufjs and compared with trajectory.csv (label "system": a real pair on loopback).
add_test(NAME recording_npm
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_recording_npm.sh $<TARGET_FILE:teleop-sim>
          ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(recording_npm PROPERTIES LABELS system TIMEOUT 300 SKIP_RETURN_CODE 77
  RUN_SERIAL TRUE
  REQUIRED_FILES "$<TARGET_FILE:teleop-master>;$<TARGET_FILE:teleop-slave>;$<TARGET_FILE:teleop-report>")

# A live teleop-monitor read by npm's Foxglove WebSocket client (label "system": a real pair on
# loopback and the monitor): run_foxglove_live.sh installs @foxglove/ws-protocol, ws and
# protobufjs into the build tree (once); foxglove_client.mjs subscribes to every advertised
# channel and decodes with the advertised schemas; the values are compared with each side's
# recording. Skipped (77) without npm or its registry.
add_test(NAME monitor_foxglove
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_foxglove_live.sh ${CMAKE_CURRENT_SOURCE_DIR}
          ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/monitor_foxglove)
set_tests_properties(monitor_foxglove PROPERTIES LABELS system TIMEOUT 300 SKIP_RETURN_CODE 77
  RUN_SERIAL TRUE
  REQUIRED_FILES "$<TARGET_FILE:teleop-master>;$<TARGET_FILE:teleop-slave>;$<TARGET_FILE:teleop-monitor>;$<TARGET_FILE:teleop-ws-probe>")
