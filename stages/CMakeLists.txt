# Thin executables, one per stage: parse options, echo them, call the library, map errors.
add_executable(shimmy-mesh shimmy_mesh.cpp)
target_link_libraries(shimmy-mesh PRIVATE shimmy::mesh shimmy::flags)
install(TARGETS shimmy-mesh RUNTIME DESTINATION bin)
add_executable(shimmy-reduce shimmy_reduce.cpp)
target_link_libraries(shimmy-reduce PRIVATE shimmy::reduce shimmy::flags)
install(TARGETS shimmy-reduce RUNTIME DESTINATION bin)
add_executable(shimmy-assemble shimmy_assemble.cpp)
target_link_libraries(shimmy-assemble PRIVATE shimmy::assemble shimmy::flags)
install(TARGETS shimmy-assemble RUNTIME DESTINATION bin)
add_executable(shimmy-analyse shimmy_analyse.cpp analyse_systems.cpp)
target_link_libraries(shimmy-analyse PRIVATE shimmy::analyse shimmy::assemble shimmy::flags)
find_program(SHIMMY_SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
target_compile_definitions(shimmy-analyse PRIVATE
  SHIMMY_PYTHON="${SHIMMY_SYSTEM_PYTHON3}"
  SHIMMY_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/shimmy_plot.py")
install(TARGETS shimmy-analyse RUNTIME DESTINATION bin)
