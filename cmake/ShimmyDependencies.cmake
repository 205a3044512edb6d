# Every dependency comes from a Debian package; scripts/install-deps.sh installs them.
# A missing one stops the configure step with the name of the package to install.

macro(shimmy_require_found found_var what debian_package)
  if(NOT ${found_var})
    message(FATAL_ERROR
      "shimmy: ${what} not found. Install the Debian package '${debian_package}' "
      "(scripts/install-deps.sh installs every dependency).")
  endif()
endmacro()

find_package(Threads REQUIRED)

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

set(HDF5_PREFER_PARALLEL OFF)
find_package(HDF5 1.10 QUIET COMPONENTS C)
shimmy_require_found(HDF5_FOUND "HDF5 C library" libhdf5-dev)
# shimmy::hdf5 links the static archive libhdf5-dev ships beside the shared library, where
# there is one. The shared libhdf5 of Debian loads 35 more libraries (libcurl and its TLS,
# Kerberos and LDAP stack, for the remote-file drivers the stages never use): their
# relocations took 15 of the 35 ms a stage spent before main(), for each run of every
# stage. The archive brings in only the objects the stages call.
set(SHIMMY_HDF5_LIBRARIES ${HDF5_C_LIBRARIES})
foreach(lib ${HDF5_C_LIBRARIES})
  if(lib MATCHES "/libhdf5(_serial)?\\.so$")
    get_filename_component(dir "${lib}" DIRECTORY)
    if(EXISTS "${dir}/libhdf5.a")
      find_library(SHIMMY_SZIP_LIBRARY NAMES sz)
      find_library(SHIMMY_ZLIB_LIBRARY NAMES z)
      if(SHIMMY_SZIP_LIBRARY AND SHIMMY_ZLIB_LIBRARY)
        set(SHIMMY_HDF5_LIBRARIES "${dir}/libhdf5.a" ${SHIMMY_SZIP_LIBRARY} ${SHIMMY_ZLIB_LIBRARY} ${CMAKE_DL_LIBS} m)
      endif()
    endif()
  endif()
endforeach()
add_library(shimmy_hdf5 INTERFACE IMPORTED)
target_include_directories(shimmy_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(shimmy_hdf5 INTERFACE ${SHIMMY_HDF5_LIBRARIES} Threads::Threads)
target_compile_definitions(shimmy_hdf5 INTERFACE ${HDF5_DEFINITIONS})
add_library(shimmy::hdf5 ALIAS shimmy_hdf5)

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
# <PREFIX>_<lib>_LIBRARY (<PREFIX>_<lib>_ARCHIVE with STATIC).
#
# STATIC takes each library's static archive where the package ships one (the shared one
# otherwise): a stage then loads fewer shared libraries at start-up, each of which costs
# its relocations for every run of every stage. The archives of all STATIC packages are
# linked as one group, shimmy::numeric_libraries, followed by the shared libraries they
# call (shimmy_numeric_libraries_done): they call each other in both orders (SUNDIALS's
# KLU solver calls KLU; which target comes first on a link line is CMake's choice), and
# what calls LAPACK or BLAS links this target rather than theirs, so that those come after
# every archive that calls them.
add_library(shimmy_numeric_libraries INTERFACE IMPORTED)
add_library(shimmy::numeric_libraries ALIAS shimmy_numeric_libraries)
function(shimmy_plain_libraries name prefix header debian_package)
  cmake_parse_arguments(arg "STATIC" "PATH_SUFFIX;WHAT" "LIBS" ${ARGN})
  find_path(${prefix}_INCLUDE_DIR ${header} PATH_SUFFIXES ${arg_PATH_SUFFIX})
  shimmy_require_found(${prefix}_INCLUDE_DIR "${arg_WHAT} headers" ${debian_package})
  set(libs)
  foreach(lib ${arg_LIBS})
    if(arg_STATIC)
      set(var ${prefix}_${lib}_ARCHIVE)
      find_library(${var} NAMES lib${lib}.a ${lib})
    else()
      set(var ${prefix}_${lib}_LIBRARY)
      find_library(${var} NAMES ${lib})
    endif()
    shimmy_require_found(${var} "${arg_WHAT} ${lib}" ${debian_package})
    list(APPEND libs ${${var}})
  endforeach()
  add_library(shimmy_${name} INTERFACE IMPORTED)
  target_include_directories(shimmy_${name} SYSTEM INTERFACE ${${prefix}_INCLUDE_DIR})
  if(arg_STATIC)
    set_property(GLOBAL APPEND PROPERTY SHIMMY_STATIC_ARCHIVES ${libs})
    target_link_libraries(shimmy_${name} INTERFACE shimmy_numeric_libraries)
  else()
    target_link_libraries(shimmy_${name} INTERFACE ${libs})
  endif()
  add_library(shimmy::${name} ALIAS shimmy_${name})
endfunction()

# The group of the STATIC packages' archives, followed by the shared libraries they call.
function(shimmy_numeric_libraries_done)
  get_property(archives GLOBAL PROPERTY SHIMMY_STATIC_ARCHIVES)
  list(JOIN archives "," group)
  target_link_libraries(shimmy_numeric_libraries INTERFACE "$<LINK_GROUP:RESCAN,${group}>" ${ARGN})
endfunction()

# Nettle's SHA-256 (the provenance of every input): no CMake config.
shimmy_plain_libraries(nettle NETTLE nettle/sha2.h nettle-dev WHAT Nettle LIBS nettle)

# BLAS and LAPACK: OpenBLAS's pthread build (io/blas.h), from its static archive. CHOLMOD,
# reduce's supernodal triangular solves and io/dense.cpp's decompositions call it. The
# shared library (what Debian's alternatives point libblas.so.3 at) cost every run of
# every stage its 16,000 relocations, 5 ms of `shimmy-analyse --help`'s 18. Its Fortran
# LAPACK calls libgfortran. The symbols io/blas.cpp looks up at run time are exported.
find_library(SHIMMY_OPENBLAS_ARCHIVE NAMES libopenblas.a
  PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-pthread /usr/lib/openblas-pthread NO_DEFAULT_PATH)
shimmy_require_found(SHIMMY_OPENBLAS_ARCHIVE "OpenBLAS (pthread build) static archive" libopenblas-pthread-dev)
find_library(SHIMMY_GFORTRAN_LIBRARY NAMES gfortran libgfortran.so.5)
shimmy_require_found(SHIMMY_GFORTRAN_LIBRARY "GNU Fortran runtime (OpenBLAS's LAPACK)" libgfortran5)
set_property(GLOBAL APPEND PROPERTY SHIMMY_STATIC_ARCHIVES ${SHIMMY_OPENBLAS_ARCHIVE})
target_link_options(shimmy_numeric_libraries INTERFACE
  "LINKER:--undefined=openblas_get_config"
  "LINKER:--export-dynamic-symbol=openblas_set_num_threads,--export-dynamic-symbol=openblas_get_config"
  "LINKER:--export-dynamic-symbol=blas_thread_shutdown_")

# SuiteSparse 5.x (CHOLMOD, UMFPACK, KLU) ships no CMake config either. Its archives call
# METIS (CHOLMOD's orderings; Debian ships only the runtime library with it), OpenMP,
# LAPACK and BLAS.
find_library(SHIMMY_METIS_LIBRARY NAMES metis libmetis.so.5)
shimmy_require_found(SHIMMY_METIS_LIBRARY "METIS (CHOLMOD's orderings)" libsuitesparse-dev)
# GNU OpenMP's runtime by name: OpenMP's CMake target would compile the project with -fopenmp.
find_library(SHIMMY_GOMP_LIBRARY NAMES gomp libgomp.so.1)
shimmy_require_found(SHIMMY_GOMP_LIBRARY "GNU OpenMP runtime (CHOLMOD's threads)" libgomp1)
shimmy_plain_libraries(suitesparse SUITESPARSE cholmod.h libsuitesparse-dev WHAT SuiteSparse PATH_SUFFIX suitesparse
  STATIC LIBS umfpack cholmod klu btf amd colamd camd ccolamd suitesparseconfig)

# SUNDIALS IDA (time integration of the descriptor systems): plain libraries, so that its
# CMake package's optional components (PETSc, hypre, ...) are not required.
shimmy_plain_libraries(sundials SHIMMY_SUNDIALS ida/ida.h libsundials-dev WHAT "SUNDIALS IDA"
  STATIC LIBS sundials_ida sundials_sunlinsolklu sundials_sunmatrixsparse sundials_nvecserial sundials_generic)
shimmy_numeric_libraries_done(${SHIMMY_METIS_LIBRARY} ${SHIMMY_GOMP_LIBRARY} ${SHIMMY_GFORTRAN_LIBRARY} Threads::Threads
  m)
