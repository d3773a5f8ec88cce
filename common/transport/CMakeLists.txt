# DDS endpoint (the only place IDL types appear), sample checks, clock-offset estimation.
add_library(teleop_transport src/endpoint.cpp src/endpoint_setup.cpp src/endpoint_reader.cpp
                             src/observer.cpp src/qos.cpp src/sample.cpp
                             src/clock_sync.cpp src/security.cpp src/console.cpp)
add_library(teleop::transport ALIAS teleop_transport)
target_include_directories(teleop_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_transport PUBLIC teleop::netem teleop::core
                                       PRIVATE teleop::idl fastrtps teleop::warnings)
