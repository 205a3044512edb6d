# Tests mirror the source tree. Every numerical unit has an analytic or external reference.
find_package(GTest 1.12 QUIET)
shimmy_require_found(GTest_FOUND "GoogleTest" libgtest-dev)
include(GoogleTest)

# Reference material from Debian packages (CalculiX and its test examples) and h5py.
find_program(SHIMMY_CCX NAMES ccx ccx_2.20 PATHS /usr/bin)
shimmy_require_found(SHIMMY_CCX "CalculiX ccx (reference solver for tests)" calculix-ccx)
set(SHIMMY_CCX_EXAMPLES "/usr/share/doc/calculix-ccx-test/examples/test")
if(NOT EXISTS "${SHIMMY_CCX_EXAMPLES}/beamf.inp.gz")
  message(FATAL_ERROR "shimmy: CalculiX reference examples not found. Install the Debian package 'calculix-ccx-test'.")
endif()
find_program(SHIMMY_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)

add_library(shimmy_test_support STATIC support/box_mesh.cpp support/calculix.cpp)
target_include_directories(shimmy_test_support PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(shimmy_test_support PUBLIC shimmy::mesh shimmy::gmsh Spectra::Spectra GTest::gtest GTest::gtest_main
                      PRIVATE shimmy::flags)
target_compile_definitions(shimmy_test_support PUBLIC
  SHIMMY_CCX="${SHIMMY_CCX}"
  SHIMMY_CCX_EXAMPLES="${SHIMMY_CCX_EXAMPLES}"
  SHIMMY_SYSTEM_PYTHON="${SHIMMY_SYSTEM_PYTHON}"
  SHIMMY_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  SHIMMY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SHIMMY_MESH_EXE="$<TARGET_FILE:shimmy-mesh>"
  SHIMMY_REDUCE_EXE="$<TARGET_FILE:shimmy-reduce>"
  SHIMMY_ANALYSE_EXE="$<TARGET_FILE:shimmy-analyse>"
  SHIMMY_ASSEMBLE_EXE="$<TARGET_FILE:shimmy-assemble>")

# The tests compile file by file (their anonymous-namespace helpers share names); the unity
# build of the tests preset batches the libraries they test, as the release build does.
set_target_properties(shimmy_test_support PROPERTIES UNITY_BUILD OFF)
function(shimmy_add_test name)
  add_executable(${name} ${ARGN})
  set_target_properties(${name} PROPERTIES UNITY_BUILD OFF)
  target_link_libraries(${name} PRIVATE shimmy_test_support shimmy::flags)
  # One OpenBLAS thread, as the stages set it (io/blas.h): two tests at a time on two
  # cores, without the pthread build's threads beside them.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ENVIRONMENT OPENBLAS_NUM_THREADS=1)
endfunction()

shimmy_add_test(test_io io/test_hdf5.cpp io/test_toml_reader.cpp io/test_dense.cpp io/test_memory.cpp)
shimmy_add_test(test_mesh
  mesh/test_quadrature.cpp
  mesh/test_elements.cpp
  mesh/test_mass_properties.cpp
  mesh/test_beam_frequencies.cpp
  mesh/test_calculix.cpp
  mesh/test_interfaces.cpp
  mesh/test_readers.cpp)
shimmy_add_test(test_reduce reduce/test_craig_bampton.cpp reduce/test_block_lanczos.cpp)
target_link_libraries(test_reduce PRIVATE shimmy::reduce)
shimmy_add_test(test_stages stages/test_shimmy_mesh.cpp stages/test_shimmy_reduce.cpp stages/test_shimmy_analyse.cpp
  stages/test_shimmy_assemble.cpp)
target_link_libraries(test_stages PRIVATE shimmy::reduce shimmy::analyse)
add_dependencies(test_stages shimmy-mesh shimmy-reduce shimmy-analyse shimmy-assemble)
shimmy_add_test(test_fuzz fuzz/test_fuzz_smoke.cpp)
target_link_libraries(test_fuzz PRIVATE shimmy_fuzz_harnesses)
add_dependencies(test_fuzz shimmy-mesh shimmy-reduce shimmy-assemble)

# The layering of the stage libraries over the include graph (and that a violation is caught).
add_test(NAME Layers.IncludesPointDownTheStack COMMAND "${PROJECT_SOURCE_DIR}/scripts/check-layers.sh" --self-test)
# The stages that only read fe.h5 or model.h5 do not load the mesher's libraries (Gmsh with
# OpenCASCADE, assimp: 0.3 s of start-up in every process), and shimmy-mesh does.
add_test(NAME Linking.OnlyShimmyMeshLoadsTheMesher COMMAND sh -c
  "for p in \"$1\" \"$2\" \"$3\"; do if ldd \"$p\" | grep -E 'libgmsh|libassimp'; then echo \"$p loads the mesher\"; exit 1; fi; done; ldd \"$4\" | grep -q libgmsh"
  linking $<TARGET_FILE:shimmy-reduce> $<TARGET_FILE:shimmy-assemble> $<TARGET_FILE:shimmy-analyse>
  $<TARGET_FILE:shimmy-mesh>)
# The sources follow .clang-format (scripts/check-format.sh names any that do not).
add_test(NAME Style.SourcesFollowClangFormat COMMAND "${PROJECT_SOURCE_DIR}/scripts/check-format.sh")

# The example gear end to end through the make DAG: mesh and reduce every part and check
# the eigenfrequency tables against the committed references (data/nose_gear/reference).
add_test(NAME ExampleGear.FrequencyTablesMatchReference
         COMMAND make -C "${PROJECT_SOURCE_DIR}/data/nose_gear" -j2 check
                 "OUT=${CMAKE_CURRENT_BINARY_DIR}/example_gear" "SHIMMY_BIN=$<TARGET_FILE_DIR:shimmy-mesh>")
set_tests_properties(ExampleGear.FrequencyTablesMatchReference PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
# The main command's result on a coarse grid: the nose gear's airborne modes against the
# study's Table 7.1 (10 %, with the parts' tables: `check`), its stability map in (V, Fz)
# with slices at two loads and six time simulations, the Hopf points at 20 kN against the
# study's 5.8 and 75 m/s (15 %) and every simulation agreeing with the map (`check-map`).
add_test(NAME ExampleGear.NoseGearAirborneModesAndStabilityMap
         COMMAND make -C "${PROJECT_SOURCE_DIR}/data/nose_gear" -j2 check check-map
                 "OUT=${CMAKE_CURRENT_BINARY_DIR}/example_gear" "SHIMMY_BIN=$<TARGET_FILE_DIR:shimmy-mesh>"
                 "FZ_SLICES=8000 20000" "SIM_V=10 45 90" "SIM_FZ=8000 20000")
set_tests_properties(ExampleGear.NoseGearAirborneModesAndStabilityMap PROPERTIES TIMEOUT 1500 RUN_SERIAL TRUE
                     DEPENDS ExampleGear.FrequencyTablesMatchReference)
# The simplified flexible gear's map through the same DAG; both shimmy Hopf points at
# Fz = 20 kN must be located (the physics is asserted in tests/assemble/test_gear_stability.cpp
# on a coarser mesh).
add_test(NAME ExampleGear.SimplifiedGearStabilityMap
         COMMAND sh -c "make -C '${PROJECT_SOURCE_DIR}/data/nose_gear' -j2 simple-map OUT='${CMAKE_CURRENT_BINARY_DIR}/example_gear' SHIMMY_BIN='$<TARGET_FILE_DIR:shimmy-mesh>' && test $(grep -c '^equilibria,HB,Hopf,.*,supercritical,1,' '${CMAKE_CURRENT_BINARY_DIR}/example_gear/simple_map/hopf-curve_special_points.csv') -eq 2")
set_tests_properties(ExampleGear.SimplifiedGearStabilityMap PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE
                     DEPENDS ExampleGear.FrequencyTablesMatchReference)

shimmy_add_test(test_analyse analyse/test_system.cpp analyse/test_tape.cpp analyse/test_continuation.cpp
                analyse/test_bifurcation.cpp analyse/test_robust_detection.cpp analyse/test_linear_algebra.cpp analyse/test_options.cpp
                analyse/test_parallel.cpp)
target_link_libraries(test_analyse PRIVATE shimmy::analyse)
shimmy_add_test(test_assemble assemble/test_multibody.cpp assemble/test_simulation.cpp assemble/test_flexible.cpp
  assemble/test_gear_stability.cpp assemble/test_element_kinds.cpp)
add_dependencies(test_assemble shimmy-mesh shimmy-reduce shimmy-assemble shimmy-analyse)
target_link_libraries(test_assemble PRIVATE shimmy::multibody_ad shimmy::assemble shimmy::analyse)

# Every command of README.md's command blocks, as written (scripts/check-readme.sh says which
# it leaves to CI: the install, build and test scripts and cmake itself).
add_test(NAME Readme.CommandsRunAsWritten
         COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/check-readme.sh" "$<TARGET_FILE_DIR:shimmy-mesh>")
set_tests_properties(Readme.CommandsRunAsWritten PROPERTIES TIMEOUT 600)
