#include "analyse/simulation.h"

#include "analyse/continuation.h"

#include "io/error.h"

#include <ida/ida.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include <Eigen/QR>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

namespace shimmy::analyse {
namespace {

struct Context {
  const System& system;
  const Vector& p;
  int n;
  bool mass_varies;
  /// Sparse Newton matrix (KLU): its solver, to be told when the pattern changes.
  SUNLinearSolver klu = nullptr;
  bool pattern_set = false;
};

Eigen::Map<const Vector> view(N_Vector v, int n) { return {N_VGetArrayPointer(v), n}; }
Eigen::Map<Vector> view_mut(N_Vector v, int n) { return {N_VGetArrayPointer(v), n}; }

/// r = B(u) u' - F(u).
int residual(realtype /*t*/, N_Vector y, N_Vector yp, N_Vector rr, void* data) {
  auto& c = *static_cast<Context*>(data);
  const Vector u = view(y, c.n), up = view(yp, c.n);
  Vector f;
  c.system.residual(u, c.p, f);
  if (!f.allFinite()) return 1;  // recoverable: IDA retries with a smaller step
  view_mut(rr, c.n) = c.system.mass_times(u, c.p, up) - f;
  return 0;
}

/// J = d r/du + cj d r/du' = d(B u')/du - F_u + cj B.
SparseMatrix newton_matrix(const Context& c, realtype cj, N_Vector y, N_Vector yp) {
  const Vector u = view(y, c.n), up = view(yp, c.n);
  SparseMatrix fu;
  c.system.jacobian(u, c.p, fu, nullptr);
  SparseMatrix j = cj * c.system.mass(u, c.p) - fu;
  if (c.mass_varies) {
    SparseMatrix bu;
    c.system.mass_jacobian(u, c.p, up, bu);
    if (bu.size() > 0) j += bu;
  }
  j.makeCompressed();
  return j;
}

/// The Newton matrix in compressed columns for KLU. Its pattern is that of F_u and B, the
/// same at every call; should it change, KLU analyses the new one.
int jacobian(realtype /*t*/, realtype cj, N_Vector y, N_Vector yp, N_Vector /*r*/, SUNMatrix jac, void* data, N_Vector,
             N_Vector, N_Vector) {
  auto& c = *static_cast<Context*>(data);
  const SparseMatrix j = newton_matrix(c, cj, y, yp);
  const auto nnz = static_cast<sunindextype>(j.nonZeros());
  sunindextype* starts = SUNSparseMatrix_IndexPointers(jac);
  sunindextype* rows = SUNSparseMatrix_IndexValues(jac);
  const bool same = c.pattern_set && starts[c.n] == nnz &&
                    std::equal(j.outerIndexPtr(), j.outerIndexPtr() + c.n + 1, starts) &&
                    std::equal(j.innerIndexPtr(), j.innerIndexPtr() + nnz, rows);
  if (!same) {
    if (SUNSparseMatrix_NNZ(jac) < nnz && SUNSparseMatrix_Reallocate(jac, nnz) != 0) return -1;
    starts = SUNSparseMatrix_IndexPointers(jac);
    rows = SUNSparseMatrix_IndexValues(jac);
    std::copy(j.outerIndexPtr(), j.outerIndexPtr() + c.n + 1, starts);
    std::copy(j.innerIndexPtr(), j.innerIndexPtr() + nnz, rows);
    if (c.pattern_set && SUNLinSol_KLUReInit(c.klu, jac, nnz, SUNKLU_REINIT_PARTIAL) != 0) return -1;
    c.pattern_set = true;
  }
  std::copy(j.valuePtr(), j.valuePtr() + nnz, SUNSparseMatrix_Data(jac));
  return 0;
}

struct SunDeleter {
  void operator()(SUNContext c) const { SUNContext_Free(&c); }
};

}  // namespace

std::vector<bool> differential_components(const System& system, const Vector& u, const Vector& p) {
  const SparseMatrix b = system.mass(u, p);
  std::vector<bool> d(system.dimension(), false);
  for (int j = 0; j < b.cols(); ++j)
    for (SparseMatrix::InnerIterator it(b, j); it; ++it)
      if (it.value() != 0.0) d[j] = true;
  return d;
}

Vector derivative_guess(const System& system, const Vector& u, const Vector& p) {
  const int n = system.dimension();
  const auto diff = differential_components(system, u, p);
  std::vector<int> idx;
  for (int i = 0; i < n; ++i)
    if (diff[i]) idx.push_back(i);
  const Matrix b(system.mass(u, p));
  Vector f;
  system.residual(u, p, f);
  Matrix bdd(idx.size(), idx.size());
  Vector fd(idx.size());
  for (std::size_t r = 0; r < idx.size(); ++r) {
    fd[r] = f[idx[r]];
    for (std::size_t c = 0; c < idx.size(); ++c) bdd(r, c) = b(idx[r], idx[c]);
  }
  const Vector x = bdd.partialPivLu().solve(fd);
  Vector up = Vector::Zero(n);
  for (std::size_t r = 0; r < idx.size(); ++r) up[idx[r]] = x[r];
  return up;
}

int project_onto_constraints(const System& system, Vector& u, const Vector& p, const Vector* reference) {
  const int n = system.dimension();
  const auto diff = differential_components(system, u, p);
  const SparseMatrix b = system.mass(u, p);
  std::vector<bool> differential_row(static_cast<std::size_t>(n), false);
  for (int j = 0; j < b.cols(); ++j)
    for (SparseMatrix::InnerIterator it(b, j); it; ++it)
      if (it.value() != 0.0) differential_row[static_cast<std::size_t>(it.row())] = true;
  std::vector<int> rows, cols;
  for (int i = 0; i < n; ++i) {
    if (!differential_row[static_cast<std::size_t>(i)]) rows.push_back(i);
    if (diff[static_cast<std::size_t>(i)]) cols.push_back(i);
  }
  if (rows.empty() || cols.empty()) return 0;
  Vector target = Vector::Zero(n);
  if (reference) system.residual(*reference, p, target);
  constexpr int k_max_iterations = 20;
  double last = INFINITY;
  for (int it = 0; it <= k_max_iterations; ++it) {
    Vector f;
    system.residual(u, p, f);
    SparseMatrix fu;
    system.jacobian(u, p, fu, nullptr);
    // The algebraic rows, judged by the size of their terms (continuation's row scales).
    const Vector scales = row_scales(fu, u);
    Vector r(static_cast<Eigen::Index>(rows.size()));
    double worst = 0.0;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      r[static_cast<Eigen::Index>(k)] = f[rows[k]] - target[rows[k]];
      worst = std::max(worst, std::abs(r[static_cast<Eigen::Index>(k)]) / scales[rows[k]]);
    }
    if (!std::isfinite(worst)) throw numerical_error("simulate: the constraints are not finite at the perturbed start");
    // A start that meets them to 1e-8 of their terms is left as it is: IDA takes it (it failed
    // from about 2e-7 on, the castering wheel at 3e-3 rad, a flexible pendulum at 1e-3), and
    // a least change would go into stiff modal coordinates too: at the nose gear's default
    // amplitude (up to 3e-10 here) it moved the piston's first mode by 2e-10 and tripled
    // some runs' steps. Then: met to round-off, or no longer improving at round-off's level.
    if (it == 0 && worst <= 1e-8) return 0;
    if (worst <= 1e-15 || (worst <= 1e-12 && worst >= 0.5 * last)) return it;
    if (it == k_max_iterations) break;
    last = worst;
    const Matrix full(fu);
    Matrix j(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(cols.size()));
    Vector weight(static_cast<Eigen::Index>(cols.size()));
    for (std::size_t c = 0; c < cols.size(); ++c) {
      weight[static_cast<Eigen::Index>(c)] = std::abs(u[cols[c]]) + 1.0;
      for (std::size_t k = 0; k < rows.size(); ++k)
        j(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(c)) =
            full(rows[k], cols[c]) * weight[static_cast<Eigen::Index>(c)];
    }
    const Eigen::CompleteOrthogonalDecomposition<Matrix> cod(j);
    if (cod.rank() < j.rows())
      throw numerical_error(
          "simulate: the perturbed start cannot be put on the constraints: {} of their {} equations are independent "
          "there (redundant constraints)",
          cod.rank(), j.rows());
    const Vector step = cod.solve(r).cwiseProduct(weight);
    for (std::size_t c = 0; c < cols.size(); ++c) u[cols[c]] -= step[static_cast<Eigen::Index>(c)];
  }
  throw numerical_error("simulate: the perturbed start could not be put on the constraints in {} iterations",
                        k_max_iterations);
}

void SimulationOptions::validate() const {
  using detail::require_option;
  const char* what = "simulation";
  for (const auto& [name, v] : {std::pair{"t_end", t_end},
                                {"output_interval", output_interval},
                                {"rtol", rtol},
                                {"atol", atol},
                                {"algebraic_atol", algebraic_atol}})
    require_option(v > 0 && std::isfinite(v), what, name, v, "a positive number");
  require_option(max_step >= 0 && std::isfinite(max_step), what, "max_step", max_step, "0 (IDA's choice) or a step");
  require_option(max_steps >= 1, what, "max_steps", static_cast<double>(max_steps), "at least 1");
  require_option(max_order >= 0 && max_order <= 5, what, "max_order", max_order, "0 (IDA's 5) to 5");
}

Trajectory simulate(const System& system, const Vector& u0, const Vector& up0, const Vector& p,
                    const SimulationOptions& options) {
  options.validate();
  const int n = system.dimension();
  if (u0.size() != n || up0.size() != n) throw input_error("simulate: the initial state has the wrong size");
  if (!(options.t_end > 0) || !(options.output_interval > 0))
    throw input_error("simulate: t_end and the output interval must be positive");
  const auto t0 = std::chrono::steady_clock::now();
  SUNContext raw = nullptr;
  if (SUNContext_Create(nullptr, &raw) != 0) throw numerical_error("simulate: SUNContext_Create failed");
  std::unique_ptr<std::remove_pointer_t<SUNContext>, SunDeleter> ctx(raw);
  N_Vector y = N_VNew_Serial(n, raw), yp = N_VNew_Serial(n, raw), id = N_VNew_Serial(n, raw);
  view_mut(y, n) = u0;
  view_mut(yp, n) = up0;
  const auto diff = differential_components(system, u0, p);
  for (int i = 0; i < n; ++i) NV_Ith_S(id, i) = diff[i] ? 1.0 : 0.0;
  Context context{system, p, n, !system.identity_mass()};
  void* mem = IDACreate(raw);
  // The Newton matrix by KLU's sparse LU: a flexible gear's Jacobian is 44 % full as declared,
  // and its solves (one per Newton iteration, about one per step) cost a fraction of dense ones.
  SUNMatrix a = SUNSparseMatrix(n, n, std::max<sunindextype>(n, 1), CSC_MAT, raw);
  SUNLinearSolver ls = a != nullptr ? SUNLinSol_KLU(y, a, raw) : nullptr;
  context.klu = ls;  // KLU's defaults: rows scaled by their largest entry, threshold pivoting
  auto cleanup = [&] {
    IDAFree(&mem);
    SUNLinSolFree(ls);
    SUNMatDestroy(a);
    N_VDestroy(y);
    N_VDestroy(yp);
    N_VDestroy(id);
  };
  auto check = [&](int flag, const char* what) {
    if (flag < 0) {
      cleanup();
      throw numerical_error("simulate: {} failed (IDA flag {})", what, flag);
    }
  };
  if (mem == nullptr || a == nullptr || ls == nullptr) {
    cleanup();
    throw numerical_error("simulate: IDA or its KLU linear solver could not be created");
  }
  check(IDAInit(mem, residual, 0.0, y, yp), "IDAInit");
  // Algebraic components (multipliers) are out of the error test; give them a loose
  // absolute tolerance too, so that the corrector's convergence test (which does include
  // them) does not ask index-2/3 multipliers for digits that small steps cannot deliver.
  N_Vector atol = N_VNew_Serial(n, raw);
  for (int i = 0; i < n; ++i)
    NV_Ith_S(atol, i) = diff[i] ? options.atol : options.algebraic_atol * (1.0 + std::abs(u0[i]));
  const int tol_flag = IDASVtolerances(mem, options.rtol, atol);
  N_VDestroy(atol);
  check(tol_flag, "IDASVtolerances");
  check(IDASetUserData(mem, &context), "IDASetUserData");
  check(IDASetLinearSolver(mem, ls, a), "IDASetLinearSolver");
  check(IDASetJacFn(mem, jacobian), "IDASetJacFn");
  check(IDASetId(mem, id), "IDASetId");
  check(IDASetSuppressAlg(mem, SUNTRUE), "IDASetSuppressAlg");
  check(IDASetMaxNumSteps(mem, options.max_steps), "IDASetMaxNumSteps");
  if (options.max_step > 0) check(IDASetMaxStep(mem, options.max_step), "IDASetMaxStep");
  if (options.max_order > 0) check(IDASetMaxOrd(mem, options.max_order), "IDASetMaxOrd");
  check(IDASetStopTime(mem, options.t_end), "IDASetStopTime");
  Trajectory run;
  auto output = [&](double t, const Vector& u) {
    if (options.on_output) options.on_output(t, u);
    if (options.keep_states) {
      run.t.push_back(t);
      run.u.push_back(u);
    }
  };
  output(0.0, u0);
  const auto outputs = static_cast<int>(output_count(options) - 1);
  for (int k = 1; k <= outputs; ++k) {
    const double tout = std::min(options.t_end, k * options.output_interval);
    realtype tret = 0;
    const int flag = IDASolve(mem, tout, &tret, y, yp, IDA_NORMAL);
    if (flag < 0) {
      cleanup();
      throw numerical_error("simulate: IDA failed at t = {:.6g} (flag {}) after {} outputs", tret, flag, k - 1);
    }
    output(tret, view(y, n));
    if (options.progress) options.progress(tret);
  }
  long v = 0;
  IDAGetNumSteps(mem, &v);
  run.steps = v;
  IDAGetNumResEvals(mem, &v);
  run.residual_evaluations = v;
  IDAGetNumJacEvals(mem, &v);
  run.jacobian_evaluations = v;
  cleanup();
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

const char* describe(Behaviour b) {
  switch (b) {
    case Behaviour::decaying:
      return "decaying";
    case Behaviour::growing:
      return "growing";
    case Behaviour::limit_cycle:
      return "limit cycle";
    case Behaviour::marginal:
      return "marginal";
  }
  return "marginal";
}

std::size_t output_count(const SimulationOptions& options) {
  return 1 + static_cast<std::size_t>(std::ceil(options.t_end / options.output_interval - 1e-9));
}

StreamingClassifier::StreamingClassifier(std::size_t n_samples, double reference)
    : samples_(n_samples), reference_(reference), window_(n_samples / 5) {}

void StreamingClassifier::add(double t, double value) {
  const std::size_t i = seen_++;
  const double s = value - reference_;
  const double a = std::abs(s);
  if (i < window_) first_ = std::max(first_, a);
  if (i >= 3 * window_ && i < 4 * window_) fourth_ = std::max(fourth_, a);
  if (i >= samples_ - window_) {
    last_ = std::max(last_, a);
    if (i > samples_ - window_ && (previous_ < 0) != (s < 0)) {
      const double tc = previous_t_ + (t - previous_t_) * previous_ / (previous_ - s);
      if (std::isnan(t_first_)) t_first_ = tc;
      t_last_ = tc;
      ++crossings_;
    }
  }
  previous_t_ = t;
  previous_ = s;
}

Classification StreamingClassifier::result() const {
  Classification c;
  if (samples_ < 10 || seen_ != samples_) return c;
  c.amplitude = last_;
  c.growth = first_ > 0 ? last_ / first_ : 1.0;
  if (crossings_ >= 3) c.frequency_hz = 0.5 * (crossings_ - 1) / (t_last_ - t_first_);
  // An envelope that stopped changing (the last two fifths' peaks within 5 %) after it had
  // fallen, well above where it started's hundredth: the run settled onto a cycle from above
  // (a start above a stable limit cycle had been called "decaying"); an exponential decay of
  // growth < 0.8 changes by more than 5 % a fifth.
  const bool settled = std::abs(last_ - fourth_) < 0.05 * last_;
  c.settled = settled;
  // A cycle oscillates: an envelope that settles at an offset without crossing is not one.
  const bool cycling = settled && crossings_ >= 3;
  if (c.growth < 0.8)
    c.behaviour = cycling && last_ >= 0.01 * first_ ? Behaviour::limit_cycle : Behaviour::decaying;
  else if (c.growth > 1.25)
    c.behaviour = settled ? Behaviour::limit_cycle : Behaviour::growing;
  else
    c.behaviour = Behaviour::marginal;
  return c;
}

Classification classify(const Trajectory& run, int component, double reference) {
  StreamingClassifier c(run.t.size(), reference);
  for (std::size_t i = 0; i < run.t.size(); ++i) c.add(run.t[i], run.u[i][component]);
  return c.result();
}

}  // namespace shimmy::analyse
