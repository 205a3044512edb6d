# Thin executables, one per stage: parse options, echo them, call the library, map errors.
add_executable(shimmy-mesh shimmy_mesh.cpp)
target_link_libraries(shimmy-mesh PRIVATE shimmy::mesh shimmy::flags)
target_compile_options(shimmy-mesh PRIVATE ${SHIMMY_LIGHT_OPTIMISATION})
install(TARGETS shimmy-mesh RUNTIME DESTINATION bin)
add_executable(shimmy-reduce shimmy_reduce.cpp)
target_link_libraries(shimmy-reduce PRIVATE shimmy::reduce shimmy::flags)
target_compile_options(shimmy-reduce PRIVATE ${SHIMMY_LIGHT_OPTIMISATION})
install(TARGETS shimmy-reduce RUNTIME DESTINATION bin)
add_executable(shimmy-assemble shimmy_assemble.cpp)
target_link_libraries(shimmy-assemble PRIVATE shimmy::assemble shimmy::flags)
target_compile_options(shimmy-assemble PRIVATE ${SHIMMY_LIGHT_OPTIMISATION})
install(TARGETS shimmy-assemble RUNTIME DESTINATION bin)
# Four units compiled side by side, not one unity batch: the multibody model's AD
# instantiations (multibody_system.cpp) and the demos' (demo_systems.cpp) are each the
# weight of a library.
add_executable(shimmy-analyse multibody_system.cpp shimmy_analyse.cpp demo_systems.cpp analyse_systems.cpp)
set_target_properties(shimmy-analyse PROPERTIES UNITY_BUILD OFF)
# -O3 only where the model's residuals are compiled (multibody_system.cpp).
set_source_files_properties(shimmy_analyse.cpp analyse_systems.cpp demo_systems.cpp
  PROPERTIES COMPILE_OPTIONS "${SHIMMY_LIGHT_OPTIMISATION}")
target_link_libraries(shimmy-analyse PRIVATE shimmy::analyse shimmy::assemble shimmy::flags)
find_program(SHIMMY_SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
target_compile_definitions(shimmy-analyse PRIVATE
  SHIMMY_PYTHON="${SHIMMY_SYSTEM_PYTHON3}"
  SHIMMY_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/shimmy_plot.py")
install(TARGETS shimmy-analyse RUNTIME DESTINATION bin)
