# The offline simulator library: closed loop, metrics, trajectory CSV.
add_library(teleop_sim src/sim.cpp src/metrics.cpp src/trajectory_csv.cpp)
add_library(teleop::sim ALIAS teleop_sim)
target_include_directories(teleop_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_sim PUBLIC teleop::config teleop::control teleop::dynamics
                                        teleop::scenario teleop::recording teleop::netem_models
                                 PRIVATE teleop::warnings)
