# Benchmarks: programs that print figures. Never run as tests.
add_executable(bench_mesh bench_mesh.cpp)
target_link_libraries(bench_mesh PRIVATE shimmy::mesh shimmy::flags)
add_executable(bench_reduce bench_reduce.cpp)
target_link_libraries(bench_reduce PRIVATE shimmy::reduce shimmy::suitesparse shimmy::flags)
add_executable(bench_continuation bench_continuation.cpp)
target_link_libraries(bench_continuation PRIVATE shimmy::analyse shimmy::flags)
target_include_directories(bench_continuation PRIVATE "${PROJECT_SOURCE_DIR}")
target_compile_definitions(bench_continuation PRIVATE SHIMMY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
