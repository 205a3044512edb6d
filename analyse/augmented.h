#pragma once
/// \file The problems the bifurcation layer hands to Newton and continuation: equilibria in
/// free parameters, and the minimally augmented Hopf and fold systems (see bifurcation.h).

#include "analyse/continuation.h"

#include <memory>

namespace shimmy::analyse {

/// Full parameter vector with the free ones replaced by `values`.
[[nodiscard]] Vector with_free(const Vector& p, const std::vector<int>& free, const double* values);

/// The Jacobians of the last two points a problem was asked at (the last first): what a
/// problem with a cheap residual keeps for continuation, which corrects with the Jacobian
/// of the point it steps from after taking the tangent there.
class KeptJacobians {
 public:
  /// The kept Jacobian at exactly x into `jac` (it becomes the last); false if none.
  bool find(const Vector& x, SparseMatrix& jac);
  void keep(const Vector& x, const SparseMatrix& jac);
  /// J(x) + ahead (J(x) - J(previous)) into `jac`; false unless both are kept.
  bool extrapolate(const Vector& x, const Vector& previous, double ahead, SparseMatrix& jac);

 private:
  struct Kept {
    Vector x;
    SparseMatrix jac;
  };
  Kept kept_[2];
};

/// F(u, p) = 0 with unknowns (u, p[free]). Its residual is one evaluation of F, its
/// Jacobian an AD pass per colour: Newton on it is simplified, and it keeps the Jacobians
/// of the last two points it was asked at (a branch asks at each point for its spectrum, its
/// tangent and the next step's corrector).
class EquilibriumProblem final : public Problem {
 public:
  EquilibriumProblem(const System& system, Vector p, std::vector<int> free, bool sparse);
  [[nodiscard]] int equations() const override { return n_; }
  [[nodiscard]] int unknowns() const override { return n_ + static_cast<int>(free_.size()); }
  void residual(const Vector& x, Vector& r) override;
  void jacobian(const Vector& x, SparseMatrix& jac) override;
  [[nodiscard]] bool sparse() const override { return sparse_; }
  [[nodiscard]] bool residual_is_cheap() const override { return true; }
  [[nodiscard]] Vector parameters(const Vector& x) const { return with_free(p_, free_, x.data() + n_); }
  [[nodiscard]] const System& system() const { return system_; }

 private:
  const System& system_;
  Vector p_;
  std::vector<int> free_;
  int n_;
  bool sparse_;
  KeptJacobians kept_;
};

/// What the minimally augmented Hopf and fold systems share: the system, the parameters
/// with the free ones among them, and the borders b, c of their bordered matrix
/// [A, b; c^H, 0] (complex for Hopf, real for folds).
template <typename Border>
class BorderedProblem : public Problem {
 public:
  BorderedProblem(const BorderedProblem&) = delete;
  BorderedProblem& operator=(const BorderedProblem&) = delete;
  [[nodiscard]] bool sparse() const override { return sparse_; }
  [[nodiscard]] Vector parameters(const Vector& x) const { return with_free(p_, free_, x.data() + n_); }
  [[nodiscard]] const System& system() const { return system_; }
  [[nodiscard]] const std::vector<int>& free() const { return free_; }
  /// The borders b, c (after `accept`, the null vectors of the point accepted).
  [[nodiscard]] std::pair<const Border&, const Border&> borders() const { return {b_, c_}; }

 protected:
  BorderedProblem(const System& system, Vector p, std::vector<int> free, Border b, Border c, bool sparse)
      : system_(system),
        p_(std::move(p)),
        free_(std::move(free)),
        b_(std::move(b)),
        c_(std::move(c)),
        n_(system.dimension()),
        sparse_(sparse) {}
  ~BorderedProblem() override = default;

  const System& system_;
  Vector p_;
  std::vector<int> free_;
  Border b_, c_;
  int n_;
  bool sparse_;
};

/// F(u, p) = 0, Re g = Im g = 0 with unknowns (u, p[free], w): Hopf points (one free
/// parameter) and Hopf curves (two).
///
/// The problem keeps the last point it linearised (F, F_u, F_p, B and the factors of the
/// bordered matrix M), so that a Jacobian after a residual at the same point factors M
/// once, and the adjoint system M^H [w; h] = e reuses those factors. `accept` (new
/// borders) keeps F and its derivatives and refactors only M, and only when a residual or
/// Jacobian at that point is asked for: its null vectors are those accept took the
/// borders from.
///
/// Elsewhere, when the system applies F_u to vectors cheaply (`System::cheap_jacobian_times`),
/// a residual needs no F_u: M(x) [v; g] = e is solved by iterative refinement with the
/// factors of M at the point linearised last, each sweep one F_u v and B v (about a
/// hundredth of an AD Jacobian on the nose gear). The residual is then cheap, Newton is
/// simplified, and the problem keeps the Jacobians of the last two points it was asked at
/// (continuation corrects with the Jacobian of the point it steps from). A refinement that
/// does not contract by half a sweep gives way to the linearisation at x.
class HopfProblem final : public BorderedProblem<CVector> {
 public:
  HopfProblem(const System& system, Vector p, std::vector<int> free, CVector b, CVector c, bool sparse);
  ~HopfProblem() override;
  [[nodiscard]] int equations() const override { return n_ + 2; }
  [[nodiscard]] int unknowns() const override { return n_ + static_cast<int>(free_.size()) + 1; }
  void residual(const Vector& x, Vector& r) override;
  void jacobian(const Vector& x, SparseMatrix& jac) override;
  void jacobian_ahead(const Vector& x, const Vector& previous, double ahead, SparseMatrix& jac) override;
  [[nodiscard]] bool residual_is_cheap() const override { return system_.cheap_jacobian_times(); }
  /// Refreshes the borders with the current null vectors (keeps M well conditioned).
  void accept(const Vector& x) override;
  [[nodiscard]] double omega(const Vector& x) const { return x[x.size() - 1]; }
  /// Right and left null vectors of F_u - i w B at x (from the bordered solves; after
  /// `accept(x)`, the ones it took the new borders from).
  [[nodiscard]] std::pair<CVector, CVector> null_vectors(const Vector& x);
  /// F_u and B at x, as the last evaluation holds them (valid until the next call).
  [[nodiscard]] std::pair<const SparseMatrix&, const SparseMatrix&> linearisation(const Vector& x);
  /// A problem with these parameters and borders, linearised at x: F, F_u, F_p and B copied
  /// from this one's last evaluation when it is at x (no AD passes), then M factored and the
  /// Jacobian taken, the same numbers as a new problem's at x. For the curves of both
  /// directions from one start, each on its own thread (this one is only read).
  [[nodiscard]] std::unique_ptr<HopfProblem> linearised_at(const Vector& x) const;

 private:
  struct Evaluation;
  /// F, F_u, F_p and B at x (kept from the last call at the same x).
  Evaluation& evaluate_point(const Vector& x);
  /// The same with M factored and its null vectors solved for (the adjoint one too when asked).
  const Evaluation& evaluate(const Vector& x, bool adjoint);
  /// F at x and [v; g] by iterative refinement with the factors of the last linearised
  /// point (into `refined_`); false when the refinement does not converge.
  bool refine(const Vector& x);
  std::unique_ptr<Evaluation> last_;
  struct Refined {
    Vector x, f;
    CVector v;
    Complex g;
  };
  std::unique_ptr<Refined> refined_;
  KeptJacobians kept_;  // when the residual is cheap
};

/// F(u, p) = 0, g = 0 with unknowns (u, p[free]): fold points and fold curves. Keeps the
/// last point's evaluation like HopfProblem.
class FoldProblem final : public BorderedProblem<Vector> {
 public:
  FoldProblem(const System& system, Vector p, std::vector<int> free, Vector b, Vector c, bool sparse);
  ~FoldProblem() override;
  [[nodiscard]] int equations() const override { return n_ + 1; }
  [[nodiscard]] int unknowns() const override { return n_ + static_cast<int>(free_.size()); }
  void residual(const Vector& x, Vector& r) override;
  void jacobian(const Vector& x, SparseMatrix& jac) override;
  void accept(const Vector& x) override;
  /// [v; g] and [w; h] of the bordered system and its transpose (n + 1 entries each).
  [[nodiscard]] std::pair<Vector, Vector> null_vectors(const Vector& x);

 private:
  struct Evaluation;
  const Evaluation& evaluate(const Vector& x, bool adjoint);
  std::unique_ptr<Evaluation> last_;
};

}  // namespace shimmy::analyse
