# Delay/loss/reorder models and the Fast DDS shim transport.
# teleop::netem_models is pure (no DDS, no Asio) so the simulator and the shim apply the
# identical decision sequence for a seed; teleop::netem adds the transport.
add_library(teleop_netem_models src/delay_model.cpp src/link.cpp)
add_library(teleop::netem_models ALIAS teleop_netem_models)
target_include_directories(teleop_netem_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_netem_models PUBLIC teleop::core PRIVATE teleop::warnings)

add_library(teleop_netem src/shim.cpp src/rtps_inspect.cpp)
add_library(teleop::netem ALIAS teleop_netem)
target_include_directories(teleop_netem PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_netem PUBLIC teleop::netem_models fastrtps Threads::Threads
                                   PRIVATE Boost::headers teleop::warnings)
