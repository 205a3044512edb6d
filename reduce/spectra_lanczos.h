#pragma once
/// \file Spectra's single-vector shift-invert Lanczos (SymGEigsShiftSolver) on a factor the
/// caller owns: the cross-check of the block Lanczos solver (`--eigensolver spectra`). Its
/// own unit, so that Spectra's templates are compiled once and apart from the reduction.

#include "io/eigen_types.h"

#include <functional>
#include <utility>

namespace shimmy::reduce {

/// The lowest `n` eigenpairs of (A, B) above the shift `sigma`, given y = (A - sigma B)^-1 x
/// as `solve` (on vectors of length `size`) and B (its lower triangle). Eigenvalues ascend;
/// eigenvectors are B-normalised. Throws NumericalError naming `what` if Lanczos stops
/// short.
[[nodiscard]] std::pair<Vector, Matrix> spectra_lowest_pairs(Index size,
                                                             const std::function<void(const double*, double*)>& solve,
                                                             const SparseMatrix& b, Index n, double sigma,
                                                             const char* what);

}  // namespace shimmy::reduce
