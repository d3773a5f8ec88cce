# The offline simulator library: both sides' steps (teleop::side) with the channel in memory.
add_library(teleop_sim src/sim.cpp)
add_library(teleop::sim ALIAS teleop_sim)
target_include_directories(teleop_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_sim PUBLIC teleop::config teleop::side teleop::metrics
                                        teleop::recording teleop::netem_models
                                 PRIVATE teleop::warnings)
