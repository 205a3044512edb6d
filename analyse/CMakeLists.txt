# shimmy::analyse: the continuation and bifurcation engine. Generic: it sees systems through
# analyse/system.h and must not include anything from assemble/.
# In the order of the unity build's batches of five (release and tests presets): the spectrum
# and the deflation share their dense Eigen code; the LU solvers head the second batch.
add_library(shimmy_analyse
  linear_algebra.cpp
  deflation.cpp
  detection.cpp
  bifurcation.cpp
  system.cpp
  lu_solver.cpp
  curves.cpp
  continuation.cpp
  derivative_check.cpp
  augmented.cpp
  branch_file.cpp
  location.cpp
  simulation.cpp
  equilibrium_branch.cpp)
add_library(shimmy::analyse ALIAS shimmy_analyse)
target_link_libraries(shimmy_analyse
  PUBLIC shimmy::io
  PRIVATE shimmy::suitesparse shimmy::sundials Spectra::Spectra shimmy::flags)
