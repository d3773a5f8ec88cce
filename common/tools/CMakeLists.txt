# The user's offline commands.
add_executable(teleop-sim teleop_sim.cpp)
target_link_libraries(teleop-sim PRIVATE teleop::sim teleop::cli teleop::warnings)

add_executable(teleop-bounds teleop_bounds.cpp)
target_link_libraries(teleop-bounds PRIVATE teleop::config teleop::analysis teleop::dynamics
                                            teleop::scenario teleop::cli teleop::warnings)

add_executable(teleop-report teleop_report.cpp)
target_link_libraries(teleop-report PRIVATE teleop::report teleop::sim teleop::recording teleop::netem_models
                                            teleop::cli teleop::warnings)

add_executable(teleop-compare teleop_compare.cpp)
target_link_libraries(teleop-compare PRIVATE teleop::core teleop::cli teleop::warnings)

# The live page of a running session: a read-only DDS participant with an HTTP / WebSocket server.
add_executable(teleop-monitor teleop_monitor.cpp)
target_link_libraries(teleop-monitor PRIVATE teleop::monitor teleop::cli teleop::warnings)

# The operator's console: a game controller (SDL2) or a scripted reference, to the master.
add_executable(teleop-console teleop_console.cpp)
target_link_libraries(teleop-console PRIVATE teleop::console teleop::cli teleop::warnings)
