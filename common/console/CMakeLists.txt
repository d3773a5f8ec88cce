# The operator's console (docs/design.md#the-operator): where a person's input comes from (a
# game controller, a scripted CSV reference), the master's state it shows and rumbles, and the
# loop that publishes the input on topic teleop_operator. teleop-console is its command line.
add_library(teleop_console src/console.cpp)
add_library(teleop::console ALIAS teleop_console)
target_include_directories(teleop_console PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_console PUBLIC teleop::transport teleop::gamepad teleop::core
                                     PRIVATE teleop::warnings)
