#include "analyse/augmented.h"

#include "io/check.h"
#include "io/error.h"

#include <algorithm>
#include <initializer_list>

namespace shimmy::analyse {
namespace {

using CSparse = Eigen::SparseMatrix<Complex, Eigen::ColMajor, int>;

/// max_i |z_i| by the squared moduli: std::abs of a complex is hypot, which guards against
/// overflow at about 15 ns a call (in a profile of the nose gear's map, 7 of the 52 ms its
/// refinements took); the refined null vectors are normalised (c^H v = 1), far from it.
double max_modulus(const CVector& z) { return z.size() == 0 ? 0.0 : std::sqrt(z.cwiseAbs2().maxCoeff()); }

/// [[a, col], [row^T, 0]] for any scalar; `row` is used as given (conjugate before).
template <typename Scalar>
Eigen::SparseMatrix<Scalar, Eigen::ColMajor, int> bordered(const Eigen::SparseMatrix<Scalar, Eigen::ColMajor, int>& a,
                                                           const Eigen::Matrix<Scalar, -1, 1>& col,
                                                           const Eigen::Matrix<Scalar, -1, 1>& row) {
  const int n = static_cast<int>(a.rows());
  std::vector<Eigen::Triplet<Scalar, int>> t;
  t.reserve(a.nonZeros() + 2 * n);
  for (int j = 0; j < n; ++j)
    for (typename Eigen::SparseMatrix<Scalar, Eigen::ColMajor, int>::InnerIterator it(a, j); it; ++it)
      t.emplace_back(it.row(), j, it.value());
  for (int i = 0; i < n; ++i) {
    if (col[i] != Scalar(0)) t.emplace_back(i, n, col[i]);
    if (row[i] != Scalar(0)) t.emplace_back(n, i, row[i]);
  }
  Eigen::SparseMatrix<Scalar, Eigen::ColMajor, int> m(n + 1, n + 1);
  m.setFromTriplets(t.begin(), t.end());
  m.makeCompressed();
  return m;
}

/// The Jacobian of an augmented system, [F_u, F_p[free], 0; rows], written column by column
/// into the compressed storage (through triplets, the sort took a twentieth of a Hopf
/// curve's time): F_u's columns (row indices ascending, as the AD pattern stores them), the
/// nonzeros of `fp` (F_p's free columns, in order), then, at the end of every column, the
/// entries of the dense rows below (each of the Jacobian's width: columns past the
/// parameters, such as a Hopf system's w, have only those).
SparseMatrix augmented_jacobian(const SparseMatrix& fu, const Matrix& fp, std::initializer_list<const Vector*> rows) {
  const int n = static_cast<int>(fu.rows());
  const int nf = static_cast<int>(fp.cols());
  const int nr = static_cast<int>(rows.size());
  const int cols = nr > 0 ? static_cast<int>((*rows.begin())->size()) : n + nf;
  for (const Vector* r : rows) SHIMMY_CHECK(r->size() == cols, "augmented Jacobian: rows of unequal width");
  Eigen::Index nonzeros = fu.nonZeros() + Eigen::Index(cols) * nr;
  for (int k = 0; k < nf; ++k) nonzeros += (fp.col(k).array() != 0.0).count();
  SparseMatrix jac(n + nr, cols);
  jac.resizeNonZeros(nonzeros);
  int* outer = jac.outerIndexPtr();
  int* inner = jac.innerIndexPtr();
  double* value = jac.valuePtr();
  int q = 0;
  auto put = [&](int row, double v) {
    inner[q] = row;
    value[q++] = v;
  };
  for (int j = 0; j < cols; ++j) {
    outer[j] = q;
    if (j < n) {
      for (SparseMatrix::InnerIterator it(fu, j); it; ++it) put(static_cast<int>(it.row()), it.value());
    } else if (j < n + nf) {
      const auto column = fp.col(j - n);
      for (int i = 0; i < n; ++i)
        if (column[i] != 0.0) put(i, column[i]);
    }
    int r = n;
    for (const Vector* row : rows) put(r++, (*row)[j]);
  }
  outer[cols] = q;
  return jac;
}

/// What the minimally augmented systems keep of their last point: F, F_u and the free
/// columns of F_p there.
struct PointEvaluation {
  Vector x;  // the unknowns evaluated
  Vector u, p, f;
  SparseMatrix fu;
  Matrix fp;  // n x (free parameters)
  void evaluate(const System& system, const Vector& unknowns, Vector parameters, const std::vector<int>& free) {
    x = unknowns;
    u = unknowns.head(system.dimension());
    p = std::move(parameters);
    system.residual(u, p, f);
    system.jacobian_free(u, p, free, fu, fp);
  }
};

/// Whether `last` is the evaluation of exactly these unknowns.
template <typename E>
bool holds(const std::unique_ptr<E>& last, const Vector& x) {
  return last && last->x.size() == x.size() && last->x == x;
}

}  // namespace

Vector with_free(const Vector& p, const std::vector<int>& free, const double* values) {
  Vector q = p;
  for (std::size_t k = 0; k < free.size(); ++k) q[free[k]] = values[k];
  return q;
}

bool KeptJacobians::find(const Vector& x, SparseMatrix& jac) {
  for (int k = 0; k < 2; ++k) {
    if (kept_[k].x.size() == x.size() && kept_[k].x == x) {
      jac = kept_[k].jac;
      if (k == 1) std::swap(kept_[0], kept_[1]);
      return true;
    }
  }
  return false;
}

bool KeptJacobians::extrapolate(const Vector& x, const Vector& previous, double ahead, SparseMatrix& jac) {
  SparseMatrix at;
  if (!find(x, at)) return false;  // x is kept_[0] now
  const Kept& before = kept_[1];
  if (before.x.size() != previous.size() || before.x != previous || before.jac.rows() != at.rows() ||
      before.jac.cols() != at.cols())
    return false;
  // Both Jacobians hold the AD pattern of F_u and the same dense rows: then the values
  // alone are combined, without a sparse sum's merge and allocations (a fiftieth of a Hopf
  // curve's time). Another pattern takes the sparse sum.
  const bool same_pattern =
      at.isCompressed() && before.jac.isCompressed() && at.nonZeros() == before.jac.nonZeros() &&
      std::equal(at.outerIndexPtr(), at.outerIndexPtr() + at.outerSize() + 1, before.jac.outerIndexPtr()) &&
      std::equal(at.innerIndexPtr(), at.innerIndexPtr() + at.nonZeros(), before.jac.innerIndexPtr());
  if (!same_pattern) {
    jac = at + ahead * (at - before.jac);
    return true;
  }
  jac.swap(at);  // (Eigen 3.4's SparseMatrix has no move assignment: it would copy)
  double* v = jac.valuePtr();
  const double* b = before.jac.valuePtr();
  for (Eigen::Index k = 0; k < jac.nonZeros(); ++k) v[k] += ahead * (v[k] - b[k]);
  return true;
}

void KeptJacobians::keep(const Vector& x, const SparseMatrix& jac) {
  std::swap(kept_[0], kept_[1]);
  kept_[0] = {x, jac};
}

// --- equilibria --------------------------------------------------------------------------

EquilibriumProblem::EquilibriumProblem(const System& system, Vector p, std::vector<int> free, bool sparse)
    : system_(system), p_(std::move(p)), free_(std::move(free)), n_(system.dimension()), sparse_(sparse) {}

void EquilibriumProblem::residual(const Vector& x, Vector& r) { system_.residual(x.head(n_), parameters(x), r); }

void EquilibriumProblem::jacobian(const Vector& x, SparseMatrix& jac) {
  if (kept_.find(x, jac)) return;
  SparseMatrix fu;
  Matrix fp;
  system_.jacobian_free(x.head(n_), parameters(x), free_, fu, fp);
  jac = augmented_jacobian(fu, fp, {});
  kept_.keep(x, jac);
}

// --- Hopf ----------------------------------------------------------------------------------

struct HopfProblem::Evaluation : PointEvaluation {
  double omega = 0.0;
  SparseMatrix b;
  // The bordered matrix: valid while x and the borders are unchanged.
  bool bordered = false;
  bool factors = false;  // lu holds M at x, with these borders or earlier ones (a preconditioner)
  LuSolver<Complex> lu;  // factors of M = [F_u - i w B, b; c^H, 0]
  CVector v, w;          // right and left null vectors (n entries)
  Complex g;
  bool adjoint = false;  // w computed
  // The null vectors `accept` took the new borders from (empty before it), while M is not
  // refactored with them: what null_vectors(x) gives at this x (the null space did not change).
  CVector accepted_v, accepted_w;
};

HopfProblem::HopfProblem(const System& system, Vector p, std::vector<int> free, CVector b, CVector c, bool sparse)
    : BorderedProblem(system, std::move(p), std::move(free), std::move(b), std::move(c), sparse) {}

HopfProblem::~HopfProblem() = default;

HopfProblem::Evaluation& HopfProblem::evaluate_point(const Vector& x) {
  if (!holds(last_, x)) {
    last_.reset();
    auto e = std::make_unique<Evaluation>();
    e->evaluate(system_, x, parameters(x), free_);
    e->omega = omega(x);
    e->b = system_.mass(e->u, e->p);
    last_ = std::move(e);
  }
  return *last_;
}

const HopfProblem::Evaluation& HopfProblem::evaluate(const Vector& x, bool adjoint) {
  Evaluation& e = evaluate_point(x);
  if (!e.bordered) {
    bool regular = false;
    if (sparse_) {
      const CSparse a = e.fu.cast<Complex>() - Complex(0.0, e.omega) * e.b.cast<Complex>();
      regular = e.lu.factor(bordered<Complex>(a, b_, c_.conjugate()), true);
    } else {
      // Dense factors: [F_u - i w B, b; c^H, 0] written straight into the dense matrix.
      CMatrix m = dense_pencil(e.fu, e.b, Complex(0.0, e.omega), n_ + 1);
      m.col(n_).head(n_) = b_;
      m.row(n_).head(n_) = c_.adjoint();
      regular = e.lu.factor_dense(std::move(m));
    }
    if (!regular)
      throw Singular("Hopf system: the bordered matrix is singular (borders lost the null space)",
                     "Hopf bordered matrix");
    e.factors = true;
    CVector rhs = CVector::Zero(n_ + 1);
    rhs[n_] = 1.0;
    const CVector vg = e.lu.solve(rhs);
    e.v = vg.head(n_);
    e.g = vg[n_];
    e.adjoint = false;
    e.bordered = true;
    if (refined_ && refined_->x == x) refined_.reset();  // the direct solve stands for it
  }
  if (adjoint && !e.adjoint) {
    // M^H [w; h] = e_{n+1}, M^H = [F_u^H + i w B^H, c; b^H, 0]: the same factors.
    CVector rhs = CVector::Zero(n_ + 1);
    rhs[n_] = 1.0;
    const CVector wh = e.lu.solve_adjoint(rhs);
    if (!wh.allFinite()) throw numerical_error("Hopf system: the adjoint bordered system has no finite solution");
    e.w = wh.head(n_);
    e.adjoint = true;
  }
  return e;
}

bool HopfProblem::refine(const Vector& x) {
  const Evaluation& ref = *last_;
  const Vector u = x.head(n_), p = parameters(x);
  const double w = omega(x);
  // From the nearest solution at hand: the last refined point's (a Newton iterate before
  // this one), else the linearised point's.
  CVector z(n_ + 1);
  if (refined_) {
    z << refined_->v, refined_->g;
  } else {
    z << ref.v, ref.g;
  }
  const CVector start = z;
  Vector f, f_again;
  CVector r(n_ + 1);
  constexpr int max_sweeps = 12;
  double last = INFINITY;
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    // r = e - M(x) z with (F_u - i w B)(vr + i vi) = (F_u vr + w B vi) + i (F_u vi - w B vr).
    Vector fx, fy;
    system_.jacobian_times(u, p, z.head(n_).real(), z.head(n_).imag(), sweep == 0 ? f : f_again, fx, fy);
    const Vector bvr = system_.mass_times(u, p, z.head(n_).real());
    const Vector bvi = system_.mass_times(u, p, z.head(n_).imag());
    r.head(n_).real() = -(fx + w * bvi);
    r.head(n_).imag() = -(fy - w * bvr);
    r.head(n_) -= b_ * z[n_];
    r[n_] = 1.0 - c_.dot(z.head(n_));              // dot conjugates its first argument: c^H v
    const CVector dz = ref.lu.solve_unrefined(r);  // the sweeps refine with M(x) itself
    if (!dz.allFinite() || !f.allFinite()) return false;
    z += dz;
    // In absolute sizes: relative to a growing z, a diverging sweep would look converged.
    const double size = max_modulus(dz);
    const double moved = max_modulus(z - start);
    // A sweep that does not halve the update contracts too slowly (or diverges): the
    // factors are too far away. Otherwise converged at a hundredth of how far [v; g] moved
    // from its start (an inexact Newton step with forcing term 1e-2: the residual's error
    // is a hundredth of its change, so that of Newton's next update is a hundredth of this
    // one), or at round-off.
    if (sweep > 0 && size > 0.5 * last) {
      if (size > 1e-12 * max_modulus(z)) return false;
    } else if (sweep == 0 ? size > 1e-14 * max_modulus(z) : size > std::max(1e-14 * max_modulus(z), 1e-2 * moved)) {
      last = size;
      continue;
    }
    refined_ = std::make_unique<Refined>(Refined{x, std::move(f), z.head(n_), z[n_]});
    return true;
  }
  return false;
}

void HopfProblem::residual(const Vector& x, Vector& r) {
  r.resize(n_ + 2);
  auto put = [&](const Vector& f, Complex g) {
    r.head(n_) = f;
    r[n_] = g.real();
    r[n_ + 1] = g.imag();
  };
  if (residual_is_cheap() && !holds(last_, x)) {
    if (holds(refined_, x) || (last_ && last_->factors && refine(x))) {
      put(refined_->f, refined_->g);
      return;
    }
  }
  const Evaluation& e = evaluate(x, false);
  put(e.f, e.g);
}

void HopfProblem::jacobian_ahead(const Vector& x, const Vector& previous, double ahead, SparseMatrix& jac) {
  jacobian(x, jac);  // kept (or computed and kept) as the last
  if (residual_is_cheap()) kept_.extrapolate(x, previous, ahead, jac);
}

void HopfProblem::jacobian(const Vector& x, SparseMatrix& jac) {
  const bool keep = residual_is_cheap();
  if (keep && kept_.find(x, jac)) return;
  const Evaluation& e = evaluate(x, true);
  // dM/dz v = H_r + i H_i with H = d(F_u v)/dz - i w d(B v)/dz; g_z = -w^H H.
  // With wbar = wr - i wi: H^T wbar = (Hr^T wr + Hi^T wi) + i (Hi^T wr - Hr^T wi), and
  // Hr = Hf_r + w Hb_i, Hi = Hf_i - w Hb_r. The rows h.fu[s][k] = Hf_k^T y_s (k: vr, vi;
  // s: wr, wi) come from one reverse sweep.
  System::SecondDerivativeRows h;
  system_.second_derivative_rows(e.u, e.p, e.v.real(), e.v.imag(), e.w.real(), e.w.imag(), h);
  auto rows_of = [&](const Vector(&f)[2][2], const Vector(&b)[2][2]) {
    Vector gr = -(f[0][0] + f[1][1]);
    Vector gi = -(f[0][1] - f[1][0]);
    if (h.mass_varies) {
      gr -= e.omega * (b[0][1] - b[1][0]);
      gi += e.omega * (b[0][0] + b[1][1]);
    }
    return std::pair<Vector, Vector>(gr, gi);
  };
  auto [gur, gui] = rows_of(h.fu, h.bu);
  auto [gpr, gpi] = rows_of(h.fp, h.bp);
  // g_w = -w^H (-i B) v = i w^H B v
  const CVector bv = e.b.cast<Complex>() * e.v;
  const Complex gw = Complex(0.0, 1.0) * e.w.dot(bv);  // dot conjugates the first argument
  Vector row_r(unknowns()), row_i(unknowns());
  row_r << gur, gpr(free_), gw.real();
  row_i << gui, gpi(free_), gw.imag();
  jac = augmented_jacobian(e.fu, e.fp, {&row_r, &row_i});
  if (keep) kept_.keep(x, jac);
}

std::pair<CVector, CVector> HopfProblem::null_vectors(const Vector& x) {
  // At an accepted point, the vectors of the solves with the old borders: the same null
  // space to the corrector's tolerance (A v = -g b with g converged to zero), without
  // factoring M again with the new borders only to find it.
  if (holds(last_, x) && !last_->bordered && last_->accepted_v.size() > 0)
    return {last_->accepted_v, last_->accepted_w};
  const Evaluation& e = evaluate(x, true);
  return {e.v, e.w};
}

void HopfProblem::accept(const Vector& x) {
  auto [v, w] = null_vectors(x);
  if (v.norm() > 0 && w.norm() > 0) {
    c_ = v / v.norm();
    b_ = w / w.norm();
    last_->bordered = false;  // M has new borders; F and its derivatives stand
    last_->accepted_v = std::move(v);
    last_->accepted_w = std::move(w);
  }
}

std::unique_ptr<HopfProblem> HopfProblem::linearised_at(const Vector& x) const {
  auto copy = std::make_unique<HopfProblem>(system_, p_, free_, b_, c_, sparse_);
  if (holds(last_, x)) {
    auto e = std::make_unique<Evaluation>();
    static_cast<PointEvaluation&>(*e) = *last_;  // x, u, p, F, F_u, F_p
    e->omega = last_->omega;
    e->b = last_->b;
    copy->last_ = std::move(e);
  }
  SparseMatrix jac;
  copy->jacobian(x, jac);
  return copy;
}

std::pair<const SparseMatrix&, const SparseMatrix&> HopfProblem::linearisation(const Vector& x) {
  const Evaluation& e = evaluate_point(x);  // M's factors are not needed
  return {e.fu, e.b};
}

// --- fold ----------------------------------------------------------------------------------

struct FoldProblem::Evaluation : PointEvaluation {
  LuSolver<double> lu;   // factors of [F_u, b; c^T, 0]
  Vector vg, wh;         // [v; g] and [w; h]
  bool adjoint = false;  // wh computed
};

FoldProblem::FoldProblem(const System& system, Vector p, std::vector<int> free, Vector b, Vector c, bool sparse)
    : BorderedProblem(system, std::move(p), std::move(free), std::move(b), std::move(c), sparse) {}

FoldProblem::~FoldProblem() = default;

const FoldProblem::Evaluation& FoldProblem::evaluate(const Vector& x, bool adjoint) {
  if (!holds(last_, x)) {
    last_.reset();
    auto e = std::make_unique<Evaluation>();
    e->evaluate(system_, x, parameters(x), free_);
    if (!e->lu.factor(bordered<double>(e->fu, b_, c_), sparse_))
      throw Singular("fold system: the bordered matrix is singular", "fold bordered matrix");
    Vector rhs = Vector::Zero(n_ + 1);
    rhs[n_] = 1.0;
    e->vg = e->lu.solve(rhs);
    last_ = std::move(e);
  }
  if (adjoint && !last_->adjoint) {
    Vector rhs = Vector::Zero(n_ + 1);
    rhs[n_] = 1.0;
    last_->wh = last_->lu.solve_adjoint(rhs);  // [F_u^T, c; b^T, 0] [w; h] = e_{n+1}
    if (!last_->wh.allFinite())
      throw numerical_error("fold system: the adjoint bordered system has no finite solution");
    last_->adjoint = true;
  }
  return *last_;
}

std::pair<Vector, Vector> FoldProblem::null_vectors(const Vector& x) {
  const Evaluation& e = evaluate(x, true);
  return {e.vg, e.wh};  // n+1 entries: the last is g (and h = g)
}

void FoldProblem::residual(const Vector& x, Vector& r) {
  const Evaluation& e = evaluate(x, false);
  r.resize(n_ + 1);
  r.head(n_) = e.f;
  r[n_] = e.vg[n_];
}

void FoldProblem::jacobian(const Vector& x, SparseMatrix& jac) {
  const Evaluation& e = evaluate(x, true);
  const Vector v = e.vg.head(n_), w = e.wh.head(n_);
  System::SecondDerivativeRows h;
  system_.second_derivative_rows(e.u, e.p, v, Vector::Zero(n_), w, Vector::Zero(n_), h);
  const Vector gu = -h.fu[0][0];
  const Vector gp = -h.fp[0][0];
  Vector row(unknowns());
  row << gu, gp(free_);
  jac = augmented_jacobian(e.fu, e.fp, {&row});
}

void FoldProblem::accept(const Vector& x) {
  const auto [vg, wh] = null_vectors(x);
  const Vector v = vg.head(n_), w = wh.head(n_);
  if (v.norm() > 0 && w.norm() > 0) {
    c_ = v / v.norm();
    b_ = w / w.norm();
    last_.reset();  // new borders
  }
}

}  // namespace shimmy::analyse
