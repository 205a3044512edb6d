// Sign tests and searches along a curve, shared by the branch and curve drivers.
#include "analyse/bifurcation.h"

#include "analyse/augmented.h"
#include "analyse/detection.h"
#include "io/error.h"

#include <algorithm>

namespace shimmy::analyse::detail {

/// Sign of det of the Jacobian [F_u F_p] bordered with the tangent: changes at branch points.
int augmented_det_sign(Problem& problem, const Vector& x, const Vector& tangent) {
  SparseMatrix jac;
  problem.jacobian(x, jac);
  return augmented_det_sign(jac, tangent, problem.sparse());
}

int augmented_det_sign(const SparseMatrix& jac, const Vector& tangent, bool sparse) {
  std::vector<Eigen::Triplet<double, int>> t;
  for (int j = 0; j < jac.cols(); ++j) {
    for (SparseMatrix::InnerIterator it(jac, j); it; ++it) t.emplace_back(it.row(), j, it.value());
    t.emplace_back(jac.rows(), j, tangent[j]);
  }
  SparseMatrix a(jac.rows() + 1, jac.cols());
  a.setFromTriplets(t.begin(), t.end());
  LuSolver<double> lu;
  lu.factor(a, sparse);
  return lu.sign_log_determinant().first;
}

int jacobian_det_sign(const System& system, const Vector& u, const Vector& p, bool sparse) {
  SparseMatrix fu;
  system.jacobian(u, p, fu, nullptr);
  LuSolver<double> lu;
  lu.factor(fu, sparse);
  return lu.sign_log_determinant().first;
}

/// The corrected point where component `c` of the curve equals `bound`, between `from`
/// and `past` (which lies beyond it); empty when it cannot be located to round-off.
std::optional<CurvePoint> land_on_bound(Continuation& cont, const CurvePoint& from, const CurvePoint& past, int c,
                                        double bound) {
  const double fa = from.x[c] - bound, fb = past.x[c] - bound;
  if (!(fa * fb < 0)) return std::nullopt;
  // Directly on the hyperplane x_c = bound; a search along the arclength if that fails.
  if (auto at = cont.point_where(from, c, bound);
      at && at->tangent.dot(from.tangent.cwiseQuotient(cont.scale()).cwiseQuotient(cont.scale())) > 0 &&
      cont.distance(at->x, from.x) <= 1.5 * past.step)
    return at;
  // The bound's fraction of the step, widened a little: the corrector moves the points.
  const double h = std::min(1.0, 1.05 * fa / (fa - fb)) * past.step + 1e-300;
  auto at = locate_zero(
                cont, from, fa, fb, h, [&](const CurvePoint& q) { return q.x[c] - bound; }, 1e-13)
                .last;
  if (!at || std::abs(at->x[c] - bound) > 1e-8 * (std::abs(bound) + cont.scale()[c])) return std::nullopt;
  return at;
}

/// The complex eigenvalue (Im > 0) nearest the imaginary axis.
std::optional<int> critical_complex(const Spectrum& s) {
  std::optional<int> best;
  for (int k = 0; k < s.values.size(); ++k) {
    const Complex l = s.values[k];
    if (l.imag() <= 1e-10 * std::max(1.0, std::abs(l))) continue;
    if (!best || std::abs(l.real()) < std::abs(s.values[*best].real())) best = k;
  }
  return best;
}
/// The unknowns' natural sizes for the arclength: max(|x_j|, 1) at the start (a multiplier
/// of 2e4 N and a rotation of 1e-4 rad then weigh by their relative changes), unless the
/// options give a scale.
ContinuationOptions with_scale(ContinuationOptions o, const Vector& x0, const std::vector<double>& fixed) {
  if (o.scale.size() == x0.size()) return o;
  o.scale = x0.cwiseAbs().cwiseMax(1.0);
  const int free = static_cast<int>(fixed.size());
  for (int k = 0; k < free; ++k)
    if (fixed[k] > 0) o.scale[x0.size() - free + k] = fixed[k];
  return o;
}

}  // namespace shimmy::analyse::detail
