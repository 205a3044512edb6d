# shimmy::io: HDF5 layer, provenance, atomic outputs, strict TOML reading, CLI and progress,
# and the dense decompositions by LAPACK that every stage uses.
add_library(shimmy_io
  atomic_output.cpp
  dense.cpp
  memory.cpp
  cli.cpp
  hdf5.cpp
  progress.cpp
  provenance.cpp
  sha256.cpp
  toml_reader.cpp)
add_library(shimmy::io ALIAS shimmy_io)
target_include_directories(shimmy_io PUBLIC
  "${PROJECT_SOURCE_DIR}"
  "${PROJECT_BINARY_DIR}/generated")
target_link_libraries(shimmy_io
  PUBLIC Eigen3::Eigen hdf5::hdf5 tomlplusplus::tomlplusplus fmt::fmt spdlog::spdlog
  PRIVATE CLI11::CLI11 OpenSSL::Crypto LAPACK::LAPACK shimmy::flags)
target_compile_options(shimmy_io PRIVATE ${SHIMMY_LIGHT_OPTIMISATION})
