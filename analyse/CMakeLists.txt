# shimmy::analyse: the continuation and bifurcation engine. Generic: it sees systems through
# analyse/system.h and must not include anything from assemble/.
add_library(shimmy_analyse
  augmented.cpp
  bifurcation.cpp
  curves.cpp
  detection.cpp
  equilibrium_branch.cpp
  location.cpp
  branch_file.cpp
  continuation.cpp
  deflation.cpp
  derivative_check.cpp
  linear_algebra.cpp
  lu_solver.cpp
  simulation.cpp
  system.cpp)
add_library(shimmy::analyse ALIAS shimmy_analyse)
target_link_libraries(shimmy_analyse
  PUBLIC shimmy::io
  PRIVATE shimmy::suitesparse shimmy::sundials Spectra::Spectra shimmy::flags)
