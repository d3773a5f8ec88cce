# The master executable: wiring only.
add_executable(teleop-master main.cpp)
target_link_libraries(teleop-master PRIVATE teleop::runtime teleop::warnings)
