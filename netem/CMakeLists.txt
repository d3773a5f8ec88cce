# Delay/loss/reorder models. teleop::netem_models is pure (no DDS, no Asio) so the simulator and
# the shim apply the identical delay sequence for a seed.
add_library(teleop_netem_models src/delay_model.cpp)
add_library(teleop::netem_models ALIAS teleop_netem_models)
target_include_directories(teleop_netem_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_netem_models PUBLIC teleop::core PRIVATE teleop::warnings)
