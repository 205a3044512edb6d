# shimmy::io: HDF5 layer, provenance, atomic outputs, strict TOML reading, CLI and progress,
# and the dense decompositions by LAPACK that every stage uses.
add_library(shimmy_io
  atomic_output.cpp
  blas.cpp
  dense.cpp
  memory.cpp
  cli.cpp
  hdf5.cpp
  progress.cpp
  provenance.cpp
  sha256.cpp
  spelling.cpp
  toml_reader.cpp)
add_library(shimmy::io ALIAS shimmy_io)
add_dependencies(shimmy_io shimmy_version)  # generated/shimmy_version.h, refreshed each build
# The two units that read the revision stay out of the unity batches: a new revision then
# recompiles them alone.
set_source_files_properties(cli.cpp provenance.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(shimmy_io PUBLIC
  "${PROJECT_SOURCE_DIR}"
  "${PROJECT_BINARY_DIR}/generated")
target_link_libraries(shimmy_io
  PUBLIC Eigen3::Eigen shimmy::hdf5 tomlplusplus::tomlplusplus fmt::fmt spdlog::spdlog
  PRIVATE CLI11::CLI11 shimmy::nettle shimmy::numeric_libraries shimmy::flags)
target_compile_options(shimmy_io PRIVATE ${SHIMMY_LIGHT_OPTIMISATION})
