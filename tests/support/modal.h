#pragma once
// Test support: the lowest eigenpairs of K x = lambda M x on a subset of DOFs, by Spectra
// shift-invert Lanczos with an Eigen sparse LDL^T factor of (K - sigma M).

#include "io/eigen_types.h"

#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>
#include <Eigen/SparseCholesky>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace shimmy::test {

using IntSparse = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// P^T A P for the DOFs with keep[d] = true, renumbered in order.
inline IntSparse restrict_to(const SparseMatrix& a, const std::vector<bool>& keep) {
  std::vector<int> map(keep.size(), -1);
  int n = 0;
  for (std::size_t d = 0; d < keep.size(); ++d) {
    if (keep[d]) map[d] = n++;
  }
  std::vector<Eigen::Triplet<double, int>> t;
  t.reserve(static_cast<std::size_t>(a.nonZeros()));
  for (Index j = 0; j < a.outerSize(); ++j) {
    if (map[static_cast<std::size_t>(j)] < 0) continue;
    for (SparseMatrix::InnerIterator it(a, j); it; ++it) {
      const int r = map[static_cast<std::size_t>(it.row())];
      if (r >= 0) t.emplace_back(r, map[static_cast<std::size_t>(j)], it.value());
    }
  }
  IntSparse out(n, n);
  out.setFromTriplets(t.begin(), t.end());
  return out;
}

/// y = (K - sigma M)^{-1} x through a sparse LDL^T factor.
class ShiftInvertOp {
 public:
  using Scalar = double;
  ShiftInvertOp(const IntSparse& k, const IntSparse& m) : k_(k), m_(m) {}
  [[nodiscard]] Eigen::Index rows() const { return k_.rows(); }
  [[nodiscard]] Eigen::Index cols() const { return k_.cols(); }
  void set_shift(double sigma) {
    const IntSparse shifted = k_ - sigma * m_;
    solver_.compute(shifted);
    if (solver_.info() != Eigen::Success) throw std::runtime_error("LDL^T of K - sigma M failed");
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, rows());
    Eigen::Map<Eigen::VectorXd> y(y_out, rows());
    y = solver_.solve(x);
  }

 private:
  const IntSparse& k_;
  const IntSparse& m_;
  Eigen::SimplicialLDLT<IntSparse> solver_;
};

struct Modes {
  Eigen::VectorXd eigenvalues;  ///< ascending, omega^2
  Eigen::MatrixXd vectors;      ///< restricted DOFs, M-normalised
  [[nodiscard]] double frequency_hz(Index i) const {
    return std::sqrt(std::max(eigenvalues[i], 0.0)) / (2.0 * std::numbers::pi);
  }
};

/// The n lowest modes on the kept DOFs; `sigma` < 0 keeps K - sigma M definite for free parts.
inline Modes lowest_modes(const SparseMatrix& k, const SparseMatrix& m, const std::vector<bool>& keep, int n,
                          double sigma) {
  const IntSparse kr = restrict_to(k, keep);
  const IntSparse mr = restrict_to(m, keep);
  ShiftInvertOp op(kr, mr);
  Spectra::SparseSymMatProd<double, Eigen::Lower, Eigen::ColMajor, int> bop(mr);
  const int ncv = std::min<int>(static_cast<int>(kr.rows()), std::max(2 * n + 1, 20));
  Spectra::SymGEigsShiftSolver<ShiftInvertOp, decltype(bop), Spectra::GEigsMode::ShiftInvert> eigs(op, bop, n, ncv,
                                                                                                   sigma);
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestMagn, 1000, 1e-12, Spectra::SortRule::SmallestAlge);
  if (eigs.info() != Spectra::CompInfo::Successful) throw std::runtime_error("Spectra did not converge");
  return {eigs.eigenvalues(), eigs.eigenvectors()};
}

}  // namespace shimmy::test
