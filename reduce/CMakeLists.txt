# shimmy::reduce: Craig-Bampton, orthogonalisation, rigid-body removal, FFRF invariants,
# frequency tables, modes.h5 and its ParaView view.
# The unity build's groups, balanced by compile time as in analyse/CMakeLists.txt: no unit
# over half a minute alone (in batches of five, one took 65 s beside another).
# Craig-Bampton (21 s) compiles alone.
add_library(shimmy_reduce
  craig_bampton.cpp
  block_lanczos.cpp
  frequency_table.cpp
  sparse_cholesky.cpp
  partition.cpp
  spectra_lanczos.cpp
  invariants.cpp
  modes_file.cpp)
set_target_properties(shimmy_reduce PROPERTIES UNITY_BUILD_MODE GROUP)
set_source_files_properties(block_lanczos.cpp frequency_table.cpp sparse_cholesky.cpp PROPERTIES UNITY_GROUP solvers)  # 15 s
set_source_files_properties(partition.cpp spectra_lanczos.cpp PROPERTIES UNITY_GROUP eigenproblems)  # 20 s
set_source_files_properties(invariants.cpp modes_file.cpp PROPERTIES UNITY_GROUP results)  # 18 s
add_library(shimmy::reduce ALIAS shimmy_reduce)
target_link_libraries(shimmy_reduce
  PUBLIC shimmy::mesh
  PRIVATE shimmy::suitesparse shimmy::numeric_libraries Spectra::Spectra shimmy::flags)
