# Benchmarks (Google Benchmark); run by `make bench`, never part of make test's pass/fail.
find_package(benchmark REQUIRED)
add_executable(bench_control bench_control.cpp)
target_link_libraries(bench_control PRIVATE teleop::control teleop::dynamics teleop::sim teleop::side
                                            benchmark::benchmark teleop::test_support)

add_executable(bench_shim bench_shim.cpp)
target_link_libraries(bench_shim PRIVATE teleop::netem teleop::idl teleop::test_support)

# The machine's floor for deadline misses: bare 1 kHz SCHED_FIFO loops (bench_pair.sh, soak.sh).
add_executable(rt_floor rt_floor.cpp)
target_link_libraries(rt_floor PRIVATE teleop::core CLI11::CLI11 Threads::Threads teleop::warnings)

# recording.mcap against recording.pb for the same steps: bytes and the writer's CPU per step.
add_executable(recording_formats recording_formats.cpp)
target_link_libraries(recording_formats PRIVATE teleop::recording teleop::warnings)
