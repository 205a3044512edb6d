# Every dependency comes from a Debian package; scripts/install-deps.sh installs them.
# A missing one stops the configure step with the name of the package to install.

macro(shimmy_require_found found_var what debian_package)
  if(NOT ${found_var})
    message(FATAL_ERROR
      "shimmy: ${what} not found. Install the Debian package '${debian_package}' "
      "(scripts/install-deps.sh installs every dependency).")
  endif()
endmacro()

find_package(Eigen3 3.4 QUIET NO_MODULE)
shimmy_require_found(Eigen3_FOUND "Eigen 3.4" libeigen3-dev)

find_package(spectra 1.0 QUIET)
shimmy_require_found(spectra_FOUND "Spectra 1.0" libspectra-dev)

find_package(fmt 9 QUIET)
shimmy_require_found(fmt_FOUND "fmt" libfmt-dev)

find_package(spdlog 1.10 QUIET)
shimmy_require_found(spdlog_FOUND "spdlog" libspdlog-dev)

find_package(CLI11 2.1 QUIET)
shimmy_require_found(CLI11_FOUND "CLI11" libcli11-dev)

find_package(tomlplusplus 3.3 QUIET)
shimmy_require_found(tomlplusplus_FOUND "toml++" libtomlplusplus-dev)

find_package(assimp 5.2 QUIET)
shimmy_require_found(assimp_FOUND "assimp" libassimp-dev)

find_package(OpenSSL 3 QUIET COMPONENTS Crypto)
shimmy_require_found(OpenSSL_FOUND "OpenSSL libcrypto (SHA-256 of inputs)" libssl-dev)

set(HDF5_PREFER_PARALLEL OFF)
find_package(HDF5 1.10 QUIET COMPONENTS C)
shimmy_require_found(HDF5_FOUND "HDF5 C library" libhdf5-dev)
if(NOT TARGET hdf5::hdf5)
  add_library(hdf5::hdf5 INTERFACE IMPORTED)
  target_include_directories(hdf5::hdf5 INTERFACE ${HDF5_INCLUDE_DIRS})
  target_link_libraries(hdf5::hdf5 INTERFACE ${HDF5_C_LIBRARIES})
  target_compile_definitions(hdf5::hdf5 INTERFACE ${HDF5_DEFINITIONS})
endif()

# Gmsh 4.8 (the C++ API of the real mesher) ships no CMake config.
find_path(GMSH_INCLUDE_DIR gmsh.h)
find_library(GMSH_LIBRARY NAMES gmsh)
shimmy_require_found(GMSH_LIBRARY "Gmsh library" libgmsh-dev)
shimmy_require_found(GMSH_INCLUDE_DIR "Gmsh headers" libgmsh-dev)
add_library(shimmy_gmsh INTERFACE IMPORTED)
target_include_directories(shimmy_gmsh SYSTEM INTERFACE ${GMSH_INCLUDE_DIR})
target_link_libraries(shimmy_gmsh INTERFACE ${GMSH_LIBRARY})
add_library(shimmy::gmsh ALIAS shimmy_gmsh)

# An imported target shimmy::<name> from a header and plain libraries, for packages that
# ship no CMake config (or whose config requires optional components we do not use). A
# missing piece names the Debian package. Cache variables: <PREFIX>_INCLUDE_DIR and
# <PREFIX>_<lib>_LIBRARY.
function(shimmy_plain_libraries name prefix header debian_package)
  cmake_parse_arguments(arg "" "PATH_SUFFIX;WHAT" "LIBS" ${ARGN})
  find_path(${prefix}_INCLUDE_DIR ${header} PATH_SUFFIXES ${arg_PATH_SUFFIX})
  shimmy_require_found(${prefix}_INCLUDE_DIR "${arg_WHAT} headers" ${debian_package})
  set(libs)
  foreach(lib ${arg_LIBS})
    find_library(${prefix}_${lib}_LIBRARY NAMES ${lib})
    shimmy_require_found(${prefix}_${lib}_LIBRARY "${arg_WHAT} ${lib}" ${debian_package})
    list(APPEND libs ${${prefix}_${lib}_LIBRARY})
  endforeach()
  add_library(shimmy_${name} INTERFACE IMPORTED)
  target_include_directories(shimmy_${name} SYSTEM INTERFACE ${${prefix}_INCLUDE_DIR})
  target_link_libraries(shimmy_${name} INTERFACE ${libs})
  add_library(shimmy::${name} ALIAS shimmy_${name})
endfunction()

# SuiteSparse 5.x (CHOLMOD, UMFPACK) ships no CMake config either.
shimmy_plain_libraries(suitesparse SUITESPARSE cholmod.h libsuitesparse-dev WHAT SuiteSparse PATH_SUFFIX suitesparse
  LIBS cholmod umfpack amd colamd camd ccolamd suitesparseconfig)

# BLAS: the library CHOLMOD calls (Debian's alternatives point it at OpenBLAS); reduce's own
# supernodal triangular solves call it too.
find_package(BLAS QUIET)
shimmy_require_found(BLAS_FOUND "BLAS" libblas-dev)
# LAPACK: the dense decompositions of io/dense.cpp (the same alternatives: OpenBLAS).
find_package(LAPACK QUIET)
shimmy_require_found(LAPACK_FOUND "LAPACK" liblapack-dev)

find_package(Threads REQUIRED)

# SUNDIALS IDA (time integration of the descriptor systems): plain libraries, so that its
# CMake package's optional components (PETSc, hypre, ...) are not required.
shimmy_plain_libraries(sundials SHIMMY_SUNDIALS ida/ida.h libsundials-dev WHAT "SUNDIALS IDA"
  LIBS sundials_ida sundials_nvecserial sundials_sunmatrixsparse sundials_sunlinsolklu sundials_generic)
