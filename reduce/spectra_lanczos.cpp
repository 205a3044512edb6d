#include "reduce/spectra_lanczos.h"

#include "io/error.h"

#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace shimmy::reduce {
namespace {

/// y = (A - sigma B)^-1 x through the caller's factor (Spectra's op concept).
class FactorOp {
 public:
  using Scalar = double;
  FactorOp(Index n, const std::function<void(const double*, double*)>& solve) : n_(n), solve_(solve) {}
  [[nodiscard]] Eigen::Index rows() const { return n_; }
  [[nodiscard]] Eigen::Index cols() const { return n_; }
  void set_shift(double) {}  // the factor already includes the shift
  void perform_op(const double* x, double* y) const { solve_(x, y); }

 private:
  Index n_;
  const std::function<void(const double*, double*)>& solve_;
};

}  // namespace

std::pair<Vector, Matrix> spectra_lowest_pairs(Index size, const std::function<void(const double*, double*)>& solve,
                                               const SparseMatrix& b, Index n, double sigma, const char* what) {
  FactorOp op(size, solve);
  Spectra::SparseSymMatProd<double, Eigen::Lower, Eigen::ColMajor, int> bop(b);
  const Index ncv = std::min<Index>(size, std::max<Index>(2 * n + 1, 24));
  Spectra::SymGEigsShiftSolver<FactorOp, decltype(bop), Spectra::GEigsMode::ShiftInvert> eigs(op, bop, n, ncv, sigma);
  // Deterministic start vector: runs repeat bit for bit.
  Vector start = Vector::Ones(size);
  for (Index i = 0; i < size; ++i) start[i] += 0.5 * std::sin(0.37 * static_cast<double>(i));
  eigs.init(start.data());
  const Index converged = eigs.compute(Spectra::SortRule::LargestMagn, 2000, 1e-12, Spectra::SortRule::SmallestAlge);
  if (eigs.info() != Spectra::CompInfo::Successful) {
    throw NoConvergence(
        fmt::format("{}: the shift-invert Lanczos solver converged {} of {} eigenpairs", what, converged, n),
        static_cast<int>(converged), std::numeric_limits<double>::quiet_NaN());
  }
  return {eigs.eigenvalues(), eigs.eigenvectors()};
}

}  // namespace shimmy::reduce
