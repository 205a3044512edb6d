# shimmy::reduce: Craig-Bampton, orthogonalisation, rigid-body removal, FFRF invariants,
# frequency tables, modes.h5 and its ParaView view.
add_library(shimmy_reduce
  block_lanczos.cpp
  craig_bampton.cpp
  frequency_table.cpp
  invariants.cpp
  modes_file.cpp
  partition.cpp
  sparse_cholesky.cpp
  spectra_lanczos.cpp)
add_library(shimmy::reduce ALIAS shimmy_reduce)
target_link_libraries(shimmy_reduce
  PUBLIC shimmy::mesh
  PRIVATE shimmy::suitesparse BLAS::BLAS Spectra::Spectra shimmy::flags)
