#pragma once
/// \file The problems the bifurcation layer hands to Newton and continuation: equilibria in
/// free parameters, and the minimally augmented Hopf and fold systems (see bifurcation.h).

#include "analyse/continuation.h"

namespace shimmy::analyse {

/// Full parameter vector with the free ones replaced by `values`.
[[nodiscard]] Vector with_free(const Vector& p, const std::vector<int>& free, const double* values);

/// F(u, p) = 0 with unknowns (u, p[free]).
class EquilibriumProblem final : public Problem {
 public:
  EquilibriumProblem(const System& system, Vector p, std::vector<int> free, bool sparse);
  [[nodiscard]] int equations() const override { return n_; }
  [[nodiscard]] int unknowns() const override { return n_ + static_cast<int>(free_.size()); }
  void residual(const Vector& x, Vector& r) override;
  void jacobian(const Vector& x, SparseMatrix& jac) override;
  [[nodiscard]] bool sparse() const override { return sparse_; }
  [[nodiscard]] Vector parameters(const Vector& x) const { return with_free(p_, free_, x.data() + n_); }
  [[nodiscard]] const System& system() const { return system_; }

 private:
  const System& system_;
  Vector p_;
  std::vector<int> free_;
  int n_;
  bool sparse_;
};

/// F(u, p) = 0, Re g = Im g = 0 with unknowns (u, p[free], w): Hopf points (one free
/// parameter) and Hopf curves (two).
class HopfProblem final : public Problem {
 public:
  HopfProblem(const System& system, Vector p, std::vector<int> free, CVector b, CVector c, bool sparse);
  [[nodiscard]] int equations() const override { return n_ + 2; }
  [[nodiscard]] int unknowns() const override { return n_ + static_cast<int>(free_.size()) + 1; }
  void residual(const Vector& x, Vector& r) override;
  void jacobian(const Vector& x, SparseMatrix& jac) override;
  [[nodiscard]] bool sparse() const override { return sparse_; }
  /// Refreshes the borders with the current null vectors (keeps M well conditioned).
  void accept(const Vector& x) override;
  [[nodiscard]] Vector parameters(const Vector& x) const { return with_free(p_, free_, x.data() + n_); }
  [[nodiscard]] double omega(const Vector& x) const { return x[x.size() - 1]; }
  /// Right and left null vectors of F_u - i w B at x (from the bordered solves).
  [[nodiscard]] std::pair<CVector, CVector> null_vectors(const Vector& x);

 private:
  struct Evaluation;
  void evaluate(const Vector& x, bool adjoint, Evaluation& e);
  const System& system_;
  Vector p_;
  std::vector<int> free_;
  CVector b_, c_;
  int n_;
  bool sparse_;
};

/// F(u, p) = 0, g = 0 with unknowns (u, p[free]): fold points and fold curves.
class FoldProblem final : public Problem {
 public:
  FoldProblem(const System& system, Vector p, std::vector<int> free, Vector b, Vector c, bool sparse);
  [[nodiscard]] int equations() const override { return n_ + 1; }
  [[nodiscard]] int unknowns() const override { return n_ + static_cast<int>(free_.size()); }
  void residual(const Vector& x, Vector& r) override;
  void jacobian(const Vector& x, SparseMatrix& jac) override;
  [[nodiscard]] bool sparse() const override { return sparse_; }
  void accept(const Vector& x) override;
  [[nodiscard]] Vector parameters(const Vector& x) const { return with_free(p_, free_, x.data() + n_); }
  [[nodiscard]] std::pair<Vector, Vector> null_vectors(const Vector& x);

 private:
  const System& system_;
  Vector p_;
  std::vector<int> free_;
  Vector b_, c_;
  int n_;
  bool sparse_;
};

}  // namespace shimmy::analyse
