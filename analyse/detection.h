#pragma once
/// \file Internal to analyse/: the tests and searches that find special points along a
/// curve (sign changes of determinants, zeros of scalar test functions, landing on a
/// parameter bound), shared by the equilibrium branches (equilibrium_branch.cpp) and the
/// two-parameter curves (curves.cpp), and the Lyapunov coefficient from factors a caller
/// already has (location.cpp). Not part of the engine's interface (bifurcation.h).

#include "analyse/augmented.h"
#include "analyse/bifurcation.h"
#include "analyse/linear_algebra.h"

#include <chrono>
#include <cmath>
#include <optional>
#include <vector>

namespace shimmy::analyse::detail {

using Clock = std::chrono::steady_clock;
using CSparse = Eigen::SparseMatrix<Complex, Eigen::ColMajor, int>;

/// Sign of det of the Jacobian [F_u F_p] bordered with the tangent: changes at branch points.
int augmented_det_sign(Problem& problem, const Vector& x, const Vector& tangent);
/// The same from the m x (m+1) Jacobian `jac` at the point, evaluated already.
int augmented_det_sign(const SparseMatrix& jac, const Vector& tangent, bool sparse);

/// Sign of det F_u: changes at folds.
int jacobian_det_sign(const System& system, const Vector& u, const Vector& p, bool sparse);

/// What a search along a curve for a special point found.
struct Found {
  /// The corrected point within the tolerance of the change: empty when the corrector failed
  /// on the way or the iterations ran out (the point is detected, not located: a value near
  /// it is not reported as its place).
  std::optional<CurvePoint> at;
  /// The corrected points nearest the change on either side (empty: the search's own ends),
  /// which bracket it in any case.
  std::optional<CurvePoint> before, after;
  /// The last corrected point, located or not (land_on_bound judges it itself).
  std::optional<CurvePoint> last;
};

/// Illinois (modified regula falsi) on a scalar test along the curve, s in [0, h] from `a`.
template <typename Test>
Found locate_zero(Continuation& cont, const CurvePoint& a, double fa, double fb, double h, Test test,
                  double tolerance) {
  double s0 = 0.0, s1 = h;
  double f0 = fa, f1 = fb;
  Found found;
  int side = 0;
  for (int it = 0; it < 60; ++it) {
    const double s = (f1 * s0 - f0 * s1) / (f1 - f0);
    auto p = cont.point_at(a, s);
    if (!p) return found;
    const double f = test(*p);
    found.last = p;
    if (std::abs(s1 - s0) < tolerance || f == 0.0) {
      found.at = std::move(p);
      return found;
    }
    if ((f > 0) == (f1 > 0)) {
      s1 = s;
      f1 = f;
      if (side == -1) f0 *= 0.5;
      side = -1;
      found.after = std::move(p);
    } else {
      s0 = s;
      f0 = f;
      if (side == +1) f1 *= 0.5;
      side = +1;
      found.before = std::move(p);
    }
    if (std::abs(s1 - s0) < tolerance) {
      found.at = found.last;
      return found;
    }
  }
  return found;
}

/// Bisection on a sign that changes between `a` (sign `sign_a`) and arclength h along its
/// tangent (determinant signs have no useful magnitude for regula falsi): located within
/// `tolerance` (relative to |x|) of the change, or, where the corrector fails on the way
/// (at a branch point the bordered Jacobian is singular, and Newton fails near it), only
/// bracketed by the corrected points nearest it.
template <typename SignAt>
Found bisect_sign(Continuation& cont, const CurvePoint& a, double h, int sign_a, SignAt sign_at, double tolerance) {
  double s0 = 0.0, s1 = h;
  Found found;
  const double size = cont.distance(a.x, Vector::Zero(a.x.size()));
  for (int it = 0; it < 60 && s1 - s0 > tolerance * (1.0 + size); ++it) {
    const double s = 0.5 * (s0 + s1);
    auto q = cont.point_at(a, s);
    if (!q) return found;
    found.last = q;
    if (sign_at(*q) == sign_a) {
      s0 = s;
      found.before = std::move(q);
    } else {
      s1 = s;
      found.after = std::move(q);
    }
  }
  if (s1 - s0 <= tolerance * (1.0 + size)) found.at = found.last ? found.last : std::optional<CurvePoint>(a);
  return found;
}

/// The corrected point where component `c` of the curve equals `bound`, between `from`
/// and `past` (which lies beyond it); empty when it cannot be located to round-off.
std::optional<CurvePoint> land_on_bound(Continuation& cont, const CurvePoint& from, const CurvePoint& past, int c,
                                        double bound);

/// The complex eigenvalue (Im > 0) nearest the imaginary axis.
std::optional<int> critical_complex(const Spectrum& s);
/// The unknowns' natural sizes for the arclength: max(|x_j|, 1) at the start (a multiplier
/// of 2e4 N and a rotation of 1e-4 rad then weigh by their relative changes), unless the
/// options give a scale.
ContinuationOptions with_scale(ContinuationOptions o, const Vector& x0, const std::vector<double>& fixed);

/// The first Lyapunov coefficient from F_u at the point and its factors.
double first_lyapunov_with(const System& system, const Vector& u, const Vector& p, double omega, const CVector& v,
                           const CVector& w, const SparseMatrix& fu, const SparseMatrix& b, const LuSolver<double>& lu,
                           bool sparse);
/// The same at a point x of a Hopf system, from its own evaluation there: F_u and B as it
/// evaluated them (`fu_lu` the factors of that F_u) and its null vectors, conjugated when
/// its omega is negative. Throws NumericalError.
double hopf_lyapunov(const System& system, HopfProblem& hopf, const Vector& x, const LuSolver<double>& fu_lu,
                     bool sparse);

}  // namespace shimmy::analyse::detail
