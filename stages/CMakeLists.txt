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
# The multibody model in each AD number of the engine, a unit each (multibody_ad.h), at
# -O3: the units where a flexible gear's run time is decided. Linked by shimmy-analyse and
# by the tests and benchmarks that build the model's AutoDiffSystem.
add_library(shimmy_multibody_ad STATIC multibody_ad_forward.cpp multibody_ad_directions.cpp multibody_ad_second.cpp multibody_ad_hessian.cpp
                                       multibody_ad_third.cpp multibody_ad_reverse.cpp multibody_ad_chunks.cpp)
set_target_properties(shimmy_multibody_ad PROPERTIES UNITY_BUILD OFF)
target_include_directories(shimmy_multibody_ad PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(shimmy_multibody_ad PUBLIC shimmy::analyse shimmy::assemble PRIVATE shimmy::flags)
add_library(shimmy::multibody_ad ALIAS shimmy_multibody_ad)
# Four units compiled side by side, not one unity batch: the multibody model's adapter
# (multibody_system.cpp) and the demos' AD instantiations (demo_systems.cpp) are each the
# weight of a library.
add_executable(shimmy-analyse multibody_system.cpp shimmy_analyse.cpp demo_systems.cpp analyse_systems.cpp)
set_target_properties(shimmy-analyse PROPERTIES UNITY_BUILD OFF)
# -O3 only where the model's residuals are compiled (multibody_system.cpp).
set_source_files_properties(shimmy_analyse.cpp analyse_systems.cpp demo_systems.cpp
  PROPERTIES COMPILE_OPTIONS "${SHIMMY_LIGHT_OPTIMISATION}")
target_link_libraries(shimmy-analyse PRIVATE shimmy::multibody_ad shimmy::analyse shimmy::assemble shimmy::flags)
find_program(SHIMMY_SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
target_compile_definitions(shimmy-analyse PRIVATE
  SHIMMY_PYTHON="${SHIMMY_SYSTEM_PYTHON3}"
  SHIMMY_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/shimmy_plot.py")
install(TARGETS shimmy-analyse RUNTIME DESTINATION bin)
