# Libraries shared by every executable. Dependency arrows point down: control and dynamics link
# only core and Eigen.
add_subdirectory(core)
add_subdirectory(dynamics)
add_subdirectory(control)
add_subdirectory(config)
add_subdirectory(scenario)
add_subdirectory(recording)
add_subdirectory(sim)
add_subdirectory(report)
add_subdirectory(transport)
add_subdirectory(runtime)
add_subdirectory(tools)
