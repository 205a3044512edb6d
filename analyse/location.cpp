// Location of Hopf points and folds by their minimally augmented systems (augmented.h),
// and the first Lyapunov coefficient of a Hopf point (with the terms of a state-dependent
// mass matrix).
#include "analyse/bifurcation.h"

#include "analyse/augmented.h"
#include "analyse/detection.h"
#include "io/error.h"

#include <cmath>

namespace shimmy::analyse {

using namespace detail;

namespace {

/// A real bilinear form f(x, y) applied to complex arguments, by parts.
template <typename F>
CVector complexified(F f, const CVector& x, const CVector& y) {
  const Vector xr = x.real(), xi = x.imag(), yr = y.real(), yi = y.imag();
  CVector r(x.size());
  r.real() = f(xr, yr) - f(xi, yi);
  r.imag() = f(xr, yi) + f(xi, yr);
  return r;
}

/// A real trilinear form f(x, y, z) applied to complex arguments: 8 real evaluations.
template <typename F>
CVector complexified(F f, const CVector& x, const CVector& y, const CVector& z) {
  const Vector xs[2] = {x.real(), x.imag()}, ys[2] = {y.real(), y.imag()}, zs[2] = {z.real(), z.imag()};
  CVector r = CVector::Zero(x.size());
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c) {
        Complex factor = 1.0;
        for (int k = 0; k < a + b + c; ++k) factor *= Complex(0.0, 1.0);
        r += factor * f(xs[a], ys[b], zs[c]).template cast<Complex>();
      }
  return r;
}

CVector complex_bilinear(const System& s, const Vector& u, const Vector& p, const CVector& x, const CVector& y) {
  return complexified([&](const Vector& a, const Vector& b) { return s.bilinear(u, p, a, b); }, x, y);
}

/// Newton on a minimally augmented system from x: the point it gives, with its iterations
/// and residual, or unlocated with a note saying why.
SpecialPoint newton_on(PointType type, Problem& problem, Vector& x, const NewtonOptions& options) {
  const NewtonResult r = newton(problem, x, options);
  SpecialPoint sp;
  sp.type = type;
  sp.newton_iterations = r.iterations;
  sp.newton_updates = r.update_norms;
  sp.scaled_residual = r.scaled_residual;
  sp.located = r.converged;
  if (!r.converged)
    sp.note = fmt::format(
        "Newton on the {} system did not converge ({} iterations, scaled residual {:.3g}, "
        "last scaled update {:.3g})",
        type == PointType::hopf ? "Hopf" : "fold", r.iterations, r.scaled_residual,
        r.update_norms.empty() ? std::numeric_limits<double>::quiet_NaN() : r.update_norms.back());
  return sp;
}

}  // namespace

SpecialPoint locate_hopf(const System& system, const Vector& u, const Vector& p, int parameter, Complex lambda,
                         const CVector& q, const NewtonOptions& options, const EigenOptions& eigen, bool lyapunov) {
  const int n = system.dimension();
  const bool sparse = use_sparse(system, eigen);
  // The borders: c = q and b = B q. The bordered matrix is regular when both are not
  // orthogonal to the null vectors v, w of F_u - i w B, and w^H B v != 0 at a simple
  // eigenvalue: B q needs no left vector, where an inverse-iteration step for it costs
  // an F_u and a complex factorisation.
  CVector b = system.mass(u, p).cast<Complex>() * q;
  if (!b.allFinite() || b.norm() == 0) b = q;
  HopfProblem hp(system, p, {parameter}, b.normalized(), q.normalized(), sparse);
  Vector x(n + 2);
  x << u, p[parameter], std::abs(lambda.imag());
  SpecialPoint sp = newton_on(PointType::hopf, hp, x, options);
  if (!sp.located) return sp;
  sp.u = x.head(n);
  sp.p = hp.parameters(x);
  sp.omega = hp.omega(x);
  if (sp.omega < 0) sp.omega = -sp.omega;
  auto [v, wl] = hp.null_vectors(x);
  sp.mode = v.normalized();
  sp.adjoint_mode = wl.normalized();
  if (hp.omega(x) < 0) {
    sp.mode = sp.mode.conjugate().eval();
    sp.adjoint_mode = sp.adjoint_mode.conjugate().eval();
  }
  if (lyapunov) {
    // The null vectors of the bordered solves at the located point are exact to Newton's
    // tolerance (A v = -g b with g converged to zero), whatever the borders.
    try {
      LuSolver<double> lu;
      if (!lu.factor(hp.linearisation(x).first, sparse))
        throw Singular("Lyapunov coefficient: F_u is singular at the Hopf point", "F_u");
      sp.l1 = hopf_lyapunov(system, hp, x, lu, sparse);
    } catch (const NumericalError& e) {
      sp.l1 = NAN;
      sp.note = std::string("no Lyapunov coefficient: ") + e.what();
    }
  }
  return sp;
}

SpecialPoint locate_fold(const System& system, const Vector& u, const Vector& p, int parameter, const Vector& v,
                         const NewtonOptions& options, const EigenOptions& eigen) {
  const int n = system.dimension();
  const bool sparse = use_sparse(system, eigen);
  SparseMatrix fu;
  system.jacobian(u, p, fu, nullptr);
  Vector c = v.norm() > 0 ? Vector(v.normalized()) : Vector(Vector::Ones(n).normalized());
  LuSolver<double> lu;
  Vector b;
  const SparseMatrix ft = fu.transpose();
  if (lu.factor(ft, sparse)) b = lu.solve(c);
  if (b.size() == 0 || !b.allFinite() || b.norm() == 0) b = c;
  FoldProblem fp(system, p, {parameter}, b.normalized(), c, sparse);
  Vector x(n + 1);
  x << u, p[parameter];
  SpecialPoint sp = newton_on(PointType::fold, fp, x, options);
  if (!sp.located) return sp;
  sp.u = x.head(n);
  sp.p = fp.parameters(x);
  sp.mode = fp.null_vectors(x).first.head(n).normalized().cast<Complex>();
  return sp;
}
namespace detail {

double first_lyapunov_with(const System& system, const Vector& u, const Vector& p, double omega, const CVector& v,
                           const CVector& w, const SparseMatrix& fu, const SparseMatrix& b, const LuSolver<double>& lu,
                           bool sparse) {
  const CSparse bc = b.cast<Complex>();
  const CVector q = v / v.norm();
  const Complex alpha = w.dot(bc * q);  // w^H B q
  if (std::abs(alpha) == 0.0) throw numerical_error("Lyapunov coefficient: the left and right modes are B-orthogonal");
  const CVector pl = w / std::conj(alpha);  // pl^H B q = 1
  const CVector qb = q.conjugate();
  const Complex iw(0.0, omega);
  // With B(u0 + x) = B0 + B1[x] + B2[x, x] / 2, the terms B1[x] x' and B2[x, x] x' / 2 of
  // B(u) u' enter the normal form through the centre manifold's velocities
  // (x' = i w z q - i w zb qb + i w w20 z^2 - i w w02 zb^2 + ...): the quadratic forms become
  //   B~(q, q)  = F2(q, q)  - 2 i w B1[q] q,
  //   B~(q, qb) = F2(q, qb) + i w (B1[q] qb - B1[qb] q),
  // and the cubic coefficient gains
  //   - 2 i w B1[qb] w20 + i w B1[w20] qb - 2 i w B1[w11] q + i w B2[q, q] qb - 2 i w B2[q, qb] q.
  // Constant B: all of these vanish and the classical formula remains.
  // B1 and B2 are real and multilinear (B2 symmetric in its first two arguments): with
  // q = a + i b, every term is a combination of B1 and B2 on the real parts, each evaluated
  // once (14 of B1 and 6 of B2, where the complex arguments by parts would take 24 and 16).
  const auto b1 = [&](const Vector& x, const Vector& z) { return system.mass_derivative(u, p, x, z); };
  const auto b2 = [&](const Vector& x, const Vector& y, const Vector& z) {
    return system.mass_second_derivative(u, p, x, y, z);
  };
  // F's multilinear forms are symmetric, so with q = a + i b the complex arguments take
  // fewer real evaluations than by parts: B(q, qb) = B(a, a) + B(b, b) and
  // B(q, q) = B(a, a) - B(b, b) + 2 i B(a, b) from three, C(q, q, qb) from four (below).
  const Vector qa = q.real(), qi = q.imag();
  const Vector baa = system.bilinear(u, p, qa, qa), bbb = system.bilinear(u, p, qi, qi);
  CVector b_qqb = (baa + bbb).cast<Complex>();
  CVector b_qq(q.size());
  b_qq.real() = baa - bbb;
  b_qq.imag() = 2.0 * system.bilinear(u, p, qa, qi);
  // B1[q] qb - B1[qb] q = 2 i (B1[b] a - B1[a] b) and B1[q] q = B1[a] a - B1[b] b + i (B1[a] b + B1[b] a).
  const Vector m_aa = b1(qa, qa), m_ab = b1(qa, qi), m_ba = b1(qi, qa), m_bb = b1(qi, qi);
  b_qqb.real() -= 2.0 * omega * (m_ba - m_ab);
  CVector b1_qq(q.size());
  b1_qq.real() = m_aa - m_bb;
  b1_qq.imag() = m_ab + m_ba;
  b_qq -= 2.0 * iw * b1_qq;
  const Vector h11 = -lu.solve(Vector(b_qqb.real()));  // B~(q, qb) is real
  LuSolver<Complex> lc;
  const Complex s2(0.0, 2.0 * omega);
  const bool regular = sparse ? lc.factor(CSparse(s2 * bc - fu.cast<Complex>()), true)
                              : lc.factor_dense(-dense_pencil(fu, b, s2, static_cast<int>(fu.rows())));
  if (!regular) throw Singular("Lyapunov coefficient: 2 i w B - F_u is singular (1:2 resonance)", "2 i w B - F_u");
  const CVector h20 = lc.solve(b_qq);
  // C(q, q, qb) = C(a, a, a) + C(a, b, b) + i (C(a, a, b) + C(b, b, b)); B(q, h11) with h11
  // real is B(a, h11) + i B(b, h11).
  CVector cubic(q.size());
  cubic.real() =
      system.trilinear(u, p, qa, qa, qa) + system.trilinear(u, p, qa, qi, qi) + 2.0 * system.bilinear(u, p, qa, h11);
  cubic.imag() =
      system.trilinear(u, p, qa, qa, qi) + system.trilinear(u, p, qi, qi, qi) + 2.0 * system.bilinear(u, p, qi, h11);
  cubic += complex_bilinear(system, u, p, qb, h20);
  // With h20 = c + i d: B1[qb] h20 = B1[a] c + B1[b] d + i (B1[a] d - B1[b] c),
  // B1[h20] qb = B1[c] a + B1[d] b + i (B1[d] a - B1[c] b), B1[h11] q = B1[h11] a + i B1[h11] b;
  // B2[q, q] qb = B2aa a - B2bb a + 2 B2ab b + i (2 B2ab a - B2aa b + B2bb b) and
  // B2[q, qb] q = (B2aa + B2bb)(a + i b), B2xy z for B2[x, y] z.
  const Vector hc = h20.real(), hd = h20.imag();
  CVector mass_terms(q.size());
  {
    const Vector ac = b1(qa, hc), ad = b1(qa, hd), bc2 = b1(qi, hc), bd = b1(qi, hd);
    const Vector ca = b1(hc, qa), cb = b1(hc, qi), da = b1(hd, qa), db = b1(hd, qi);
    const Vector ha = b1(h11, qa), hb = b1(h11, qi);
    const Vector aa_a = b2(qa, qa, qa), aa_b = b2(qa, qa, qi), bb_a = b2(qi, qi, qa), bb_b = b2(qi, qi, qi);
    const Vector ab_a = b2(qa, qi, qa), ab_b = b2(qa, qi, qi);
    mass_terms.real() = -2.0 * (ac + bd) + (ca + db) - 2.0 * ha + (aa_a - bb_a + 2.0 * ab_b) - 2.0 * (aa_a + bb_a);
    mass_terms.imag() = -2.0 * (ad - bc2) + (da - cb) - 2.0 * hb + (2.0 * ab_a - aa_b + bb_b) - 2.0 * (aa_b + bb_b);
  }
  cubic += iw * mass_terms;
  const Complex value = pl.dot(cubic);
  return value.real() / (2.0 * omega);
}

double hopf_lyapunov(const System& system, HopfProblem& hopf, const Vector& x, const LuSolver<double>& fu_lu,
                     bool sparse) {
  const double omega = hopf.omega(x);
  auto [v, w] = hopf.null_vectors(x);
  if (omega < 0) {
    v = v.conjugate().eval();
    w = w.conjugate().eval();
  }
  const auto [fu, b] = hopf.linearisation(x);
  return first_lyapunov_with(system, x.head(system.dimension()), hopf.parameters(x), std::abs(omega), v, w, fu, b,
                             fu_lu, sparse);
}

}  // namespace detail

double first_lyapunov(const System& system, const Vector& u, const Vector& p, double omega, const CVector& v,
                      const CVector& w, bool sparse) {
  SparseMatrix fu;
  system.jacobian(u, p, fu, nullptr);
  LuSolver<double> lu;
  if (!lu.factor(fu, sparse)) throw Singular("Lyapunov coefficient: F_u is singular at the Hopf point", "F_u");
  return first_lyapunov_with(system, u, p, omega, v, w, fu, system.mass(u, p), lu, sparse);
}

}  // namespace shimmy::analyse
