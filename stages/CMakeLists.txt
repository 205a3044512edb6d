# Thin executables, one per stage: parse options, echo them, call the library, map errors.
add_executable(shimmy-mesh shimmy_mesh.cpp)
target_link_libraries(shimmy-mesh PRIVATE shimmy::mesh shimmy::flags)
install(TARGETS shimmy-mesh RUNTIME DESTINATION bin)
add_executable(shimmy-reduce shimmy_reduce.cpp)
target_link_libraries(shimmy-reduce PRIVATE shimmy::reduce shimmy::flags)
install(TARGETS shimmy-reduce RUNTIME DESTINATION bin)
