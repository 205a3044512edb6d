# shimmy::analyse: the continuation and bifurcation engine. Generic: it sees systems through
# analyse/system.h and must not include anything from assemble/.
# The unity build's groups, balanced by each file's compile time (release, one job alone):
# no unit over half a minute, so that none takes over a minute when two compile side by side
# on the two cores (each unit then takes up to twice as long). The dense Eigen code of the
# spectrum, the deflation and the LU (20-23 s each) compiles in units of its own.
add_library(shimmy_analyse
  simulation.cpp
  continuation.cpp
  branch_file.cpp
  augmented.cpp
  location.cpp
  system.cpp
  curves.cpp
  equilibrium_branch.cpp
  bifurcation.cpp
  derivative_check.cpp
  detection.cpp
  lu_solver.cpp
  deflation.cpp
  linear_algebra.cpp)
set_target_properties(shimmy_analyse PROPERTIES UNITY_BUILD_MODE GROUP)
set_source_files_properties(simulation.cpp continuation.cpp branch_file.cpp PROPERTIES UNITY_GROUP steps)  # 23 s
set_source_files_properties(augmented.cpp location.cpp system.cpp PROPERTIES UNITY_GROUP problems)  # 23 s
set_source_files_properties(curves.cpp equilibrium_branch.cpp bifurcation.cpp derivative_check.cpp detection.cpp
  PROPERTIES UNITY_GROUP runs)  # 26 s
add_library(shimmy::analyse ALIAS shimmy_analyse)
target_link_libraries(shimmy_analyse
  PUBLIC shimmy::io
  PRIVATE shimmy::suitesparse shimmy::sundials Spectra::Spectra shimmy::flags)
