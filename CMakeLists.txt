# shimmy: landing-gear shimmy analysis from FE part meshes to stability maps.
# One library per stage folder, one thin executable per stage in stages/.
cmake_minimum_required(VERSION 3.25)
project(shimmy VERSION 0.1.0 LANGUAGES CXX C
        DESCRIPTION "Landing-gear shimmy analysis: FE meshes, Craig-Bampton, flexible multibody, Hopf continuation")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SHIMMY_BUILD_TESTS "Build the test suite" ON)
option(SHIMMY_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(SHIMMY_WARNINGS_AS_ERRORS "Treat compiler warnings as errors (developer preset)" OFF)
option(SHIMMY_NATIVE "Generate code for the build machine's CPU (-march=native; release preset)" OFF)
option(SHIMMY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SHIMMY_FUZZ "Build the libFuzzer programs of fuzz/ (clang; preset fuzz)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(ShimmyCompilerFlags)
include(ShimmyDependencies)

# Version and git revision, recorded in every output file's `created_by`: written at
# configure time and refreshed at every build (cmake/GitRevision.cmake), so that a binary
# built after a commit does not carry the revision of the last configure.
find_package(Git QUIET)
set(SHIMMY_VERSION_ARGS -DSRC=${CMAKE_CURRENT_SOURCE_DIR} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/cmake/version.h.in
    -DOUT=${CMAKE_CURRENT_BINARY_DIR}/generated/shimmy_version.h -DPROJECT_VERSION=${PROJECT_VERSION}
    -DGIT_EXECUTABLE=${GIT_EXECUTABLE})
execute_process(COMMAND "${CMAKE_COMMAND}" ${SHIMMY_VERSION_ARGS} -P "${CMAKE_CURRENT_SOURCE_DIR}/cmake/GitRevision.cmake")
add_custom_target(shimmy_version
  COMMAND "${CMAKE_COMMAND}" ${SHIMMY_VERSION_ARGS} -P "${CMAKE_CURRENT_SOURCE_DIR}/cmake/GitRevision.cmake"
  BYPRODUCTS "${CMAKE_CURRENT_BINARY_DIR}/generated/shimmy_version.h"
  VERBATIM)

# Stage libraries. Dependencies point one way: stages -> assemble -> reduce -> mesh -> io and
# stages -> analyse -> io (the engine knows no landing gear; scripts/check-layers.sh checks it).
# The layers (DESIGN.md) are io < mesh < reduce < assemble, and analyse on io alone. They
# are declared heaviest first because ninja starts compiling in the order of declaration:
# a build that started with the light ones would end on the engine's heavy units alone.
add_subdirectory(io)
add_subdirectory(analyse)
add_subdirectory(reduce)
add_subdirectory(mesh)
add_subdirectory(assemble)
add_subdirectory(stages)
add_subdirectory(data)

if(SHIMMY_BUILD_TESTS OR SHIMMY_FUZZ)
  add_subdirectory(fuzz)
endif()
if(SHIMMY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SHIMMY_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The complete example of docs/continuation.md, built and run so that it cannot go stale.
add_executable(example_continuation docs/examples/continuation_example.cpp)
target_link_libraries(example_continuation PRIVATE shimmy::analyse shimmy::flags)
if(SHIMMY_BUILD_TESTS)
  add_test(NAME Docs.ContinuationExample COMMAND example_continuation WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
endif()
