# Benchmarks: programs that print figures. Never run as tests.
add_executable(bench_mesh bench_mesh.cpp)
target_link_libraries(bench_mesh PRIVATE shimmy::mesh shimmy::flags)
add_executable(bench_reduce bench_reduce.cpp)
target_link_libraries(bench_reduce PRIVATE shimmy::reduce shimmy::suitesparse shimmy::flags)
