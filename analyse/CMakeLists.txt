# shimmy::analyse: the continuation and bifurcation engine. Generic: it sees systems through
# analyse/system.h and must not include anything from assemble/.
# In the order of the unity build's batches (four files each here; release and tests
# presets), balanced by each file's compile time: ninja starts the last batch first, so the
# heaviest units, the spectrum's and the deflation's dense Eigen code, are last here and
# compile first, in batches of their own.
add_library(shimmy_analyse
  simulation.cpp
  continuation.cpp
  branch_file.cpp
  augmented.cpp
  lu_solver.cpp
  location.cpp
  system.cpp
  curves.cpp
  deflation.cpp
  equilibrium_branch.cpp
  bifurcation.cpp
  derivative_check.cpp
  linear_algebra.cpp
  detection.cpp)
set_target_properties(shimmy_analyse PROPERTIES UNITY_BUILD_BATCH_SIZE 4)
add_library(shimmy::analyse ALIAS shimmy_analyse)
target_link_libraries(shimmy_analyse
  PUBLIC shimmy::io
  PRIVATE shimmy::suitesparse shimmy::sundials Spectra::Spectra shimmy::flags)
