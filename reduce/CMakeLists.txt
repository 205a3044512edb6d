# shimmy::reduce: Craig-Bampton, orthogonalisation, rigid-body removal, FFRF invariants,
# frequency tables, modes.h5 and its ParaView view.
# In the order of the unity build's batches of five: Craig-Bampton and its eigensolvers first.
add_library(shimmy_reduce
  craig_bampton.cpp
  block_lanczos.cpp
  frequency_table.cpp
  sparse_cholesky.cpp
  partition.cpp
  spectra_lanczos.cpp
  invariants.cpp
  modes_file.cpp)
add_library(shimmy::reduce ALIAS shimmy_reduce)
target_link_libraries(shimmy_reduce
  PUBLIC shimmy::mesh
  PRIVATE shimmy::suitesparse shimmy::numeric_libraries Spectra::Spectra shimmy::flags)
