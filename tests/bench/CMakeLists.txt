# Benchmarks (Google Benchmark); run by `make bench`, never part of make test's pass/fail.
find_package(benchmark REQUIRED)
add_executable(bench_control bench_control.cpp)
target_link_libraries(bench_control PRIVATE teleop::control teleop::dynamics teleop::sim
                                            benchmark::benchmark teleop::test_support)

add_executable(bench_shim bench_shim.cpp)
target_link_libraries(bench_shim PRIVATE teleop::netem teleop::idl teleop::test_support)
