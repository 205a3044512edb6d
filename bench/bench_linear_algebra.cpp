// Benchmark of the dense factorisations a Hopf curve takes at every point of an assembled
// model (a model.h5 from shimmy-assemble, e.g. data/nose_gear/out/model.h5), at its initial
// state, each the median of repeated calls in the same run: the real LU of F_u (the tests'
// sign of det F_u and l1's real solve), the real LU of the bordered Newton matrix, the
// complex LU of the bordered Hopf matrix [F_u - i w B, b; c^H, 0] and of 2 i w B - F_u
// (l1), with their solves; beside each, the dense LU alone of the same matrix (Eigen's
// partial pivoting), the baseline for what LuSolver adds to it (equilibration, the
// eliminations, the copy for iterative refinement). Then a branch point's spectrum at the
// model's equilibrium (the deflation and LAPACK's dgeev) beside dgeev alone.
//
//   bench_linear_algebra MODEL.h5 [REPEATS]      (default 200)

#include "analyse/bifurcation.h"
#include "analyse/linear_algebra.h"
#include "analyse/lu_solver.h"
#include "bench/model_bench.h"
#include "io/dense.h"
#include "io/memory.h"

#include <fmt/format.h>
#include <Eigen/LU>

#include <algorithm>
#include <functional>
#include <random>
#include <vector>

using namespace shimmy;
using analyse::AutoDiffSystem;
using analyse::Complex;
using analyse::LuSolver;
using Vec = analyse::Vector;
using CVec = analyse::CVector;
using analyse::CMatrix;

namespace {

/// [a, col; row^T, 0] dense, for a real bordered Newton matrix with `k` borders.
Matrix bordered_dense(const SparseMatrix& a, const Matrix& cols, const Matrix& rows) {
  const Index n = a.rows(), k = cols.cols();
  Matrix m = Matrix::Zero(n + k, n + k);
  m.topLeftCorner(n, n) = Matrix(a);
  m.topRightCorner(n, k) = cols;
  m.bottomLeftCorner(k, n) = rows.transpose();
  return m;
}

void row(const std::string& what, double seconds, double baseline) {
  if (baseline > 0)
    fmt::print("{:<58} {:8.1f} us {:6.2f} x the LU alone\n", what, 1e6 * seconds, seconds / baseline);
  else
    fmt::print("{:<58} {:8.1f} us\n", what, 1e6 * seconds);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    fmt::print(stderr, "usage: bench_linear_algebra MODEL.h5 [REPEATS]\n");
    return 2;
  }
  // The malloc settings of shimmy-analyse (io/cli.cpp): freed blocks stay in the process.
  io::keep_freed_memory();
  const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 200;
  const bench::BenchModel model(argv[1]);
  const AutoDiffSystem<assemble::Multibody>& s = model.system;
  const int n = s.dimension();
  const Vec &u = model.u, &p = model.p;
  SparseMatrix fu;
  Matrix fp;
  s.jacobian(u, p, fu, &fp);
  const SparseMatrix b = s.mass(u, p);
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  CVec bc(n), cc(n);
  for (int i = 0; i < n; ++i) bc[i] = Complex(d(gen), d(gen)), cc[i] = Complex(d(gen), d(gen));
  Matrix rows(n, 3), cols(n, 3);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) rows(i, k) = d(gen), cols(i, k) = k < 2 ? fp(i, k % fp.cols()) : 0.0;
  const double omega = 50.0;
  fmt::print("{}: {} states, F_u {:.0f} % full, B {:.0f} % full; w = {} rad/s; median of {} calls\n", argv[1], n,
             100.0 * double(fu.nonZeros()) / (double(n) * n), 100.0 * double(b.nonZeros()) / (double(n) * n), omega,
             repeats);

  // Real: F_u, and the Newton matrix of a Hopf curve (three borders: F_p's columns and the
  // w column; the Hopf rows and the arclength row, random here).
  const Matrix fu_dense = Matrix(fu);
  const Matrix newton = bordered_dense(fu, cols, rows);
  const SparseMatrix newton_sparse = newton.sparseView();
  LuSolver<double> rl;
  const Vec rhs_r = Vec::Ones(n), rhs_newton = Vec::Ones(n + 3);
  const double t_fu_alone = bench::median_seconds(repeats, [&] { Eigen::PartialPivLU<Matrix> lu(fu_dense); });
  row("F_u: LuSolver::factor", bench::median_seconds(repeats, [&] { (void)rl.factor(fu, false); }), t_fu_alone);
  row("F_u: Eigen's LU alone", t_fu_alone, 0);
  row("F_u: solve (with its refinement step)", bench::median_seconds(repeats, [&] { (void)rl.solve(rhs_r); }), 0);
  const double t_newton_alone = bench::median_seconds(repeats, [&] { Eigen::PartialPivLU<Matrix> lu(newton); });
  row("Newton matrix (n + 3): LuSolver::factor",
      bench::median_seconds(repeats, [&] { (void)rl.factor(newton_sparse, false); }), t_newton_alone);
  row("Newton matrix (n + 3): Eigen's LU alone", t_newton_alone, 0);
  row("Newton matrix (n + 3): solve", bench::median_seconds(repeats, [&] { (void)rl.solve(rhs_newton); }), 0);

  // Complex: the bordered Hopf matrix and l1's 2 i w B - F_u.
  LuSolver<Complex> cl;
  auto hopf_matrix = [&] {
    CMatrix m = analyse::dense_pencil(fu, b, Complex(0.0, omega), n + 1);
    m.col(n).head(n) = bc;
    m.row(n).head(n) = cc.adjoint();
    return m;
  };
  const CMatrix hopf = hopf_matrix();
  const CVec rhs_c = CVec::Ones(n + 1);
  const double t_hopf_alone = bench::median_seconds(repeats, [&] { Eigen::PartialPivLU<CMatrix> lu(hopf); });
  row("Hopf matrix (n + 1, complex): dense_pencil and factor_dense",
      bench::median_seconds(repeats, [&] { (void)cl.factor_dense(hopf_matrix()); }), t_hopf_alone);
  row("Hopf matrix: dense_pencil alone", bench::median_seconds(repeats, [&] { (void)hopf_matrix(); }), 0);
  row("Hopf matrix: Eigen's LU alone", t_hopf_alone, 0);
  row("Hopf matrix: solve", bench::median_seconds(repeats, [&] { (void)cl.solve(rhs_c); }), 0);
  row("Hopf matrix: solve_unrefined", bench::median_seconds(repeats, [&] { (void)cl.solve_unrefined(rhs_c); }), 0);
  row("Hopf matrix: solve_adjoint", bench::median_seconds(repeats, [&] { (void)cl.solve_adjoint(rhs_c); }), 0);
  const CMatrix l1_pencil = -analyse::dense_pencil(fu, b, Complex(0.0, 2.0 * omega), n);
  const double t_l1_alone = bench::median_seconds(repeats, [&] { Eigen::PartialPivLU<CMatrix> lu(l1_pencil); });
  row("2 i w B - F_u (complex): dense_pencil and factor_dense",
      bench::median_seconds(
          repeats, [&] { (void)cl.factor_dense(-analyse::dense_pencil(fu, b, Complex(0.0, 2.0 * omega), n)); }),
      t_l1_alone);
  row("2 i w B - F_u: Eigen's LU alone", t_l1_alone, 0);
  fmt::print(
      "(complex factors eliminate {} of the Hopf matrix's unknowns first, real ones {} of F_u's)\n",
      [&] {
        (void)cl.factor_dense(hopf_matrix());
        return cl.eliminated();
      }(),
      [&] {
        (void)rl.factor(fu, false);
        return rl.eliminated();
      }());

  // The spectrum each point of a branch takes, at the equilibrium (the branch's first
  // point): the pencil's finite eigenvalues by the deflation of its infinite ones
  // (analyse/deflation.h), without and with eigenvectors, beside LAPACK's dgeev alone on a
  // matrix of the deflated size (random entries).
  Vec ue = u;
  if (!analyse::solve_equilibrium(s, ue, p, analyse::NewtonOptions{}, false).converged) {
    fmt::print(stderr, "bench_linear_algebra: no equilibrium from the model's initial state\n");
    return 1;
  }
  SparseMatrix fue;
  s.jacobian(ue, p, fue, nullptr);
  const SparseMatrix be = s.mass(ue, p);
  const analyse::EigenOptions values_only{.method = analyse::EigenMethod::dense, .vectors = false};
  const analyse::EigenOptions with_vectors{.method = analyse::EigenMethod::dense, .vectors = true};
  const int finite = s.finite_eigenvalue_count();
  const double t_spectrum = bench::median_seconds(
      repeats, [&] { (void)analyse::pencil_spectrum(fue, be, s.identity_mass(), finite, values_only); });
  Matrix square(finite, finite);
  for (Index i = 0; i < square.size(); ++i) square.data()[i] = d(gen);
  const double t_dgeev = bench::median_seconds(repeats, [&] { (void)dense::eigen(square, false); });
  row("spectrum (deflation and eigenvalues): pencil_spectrum", t_spectrum, 0);
  row("spectrum with eigenvectors: pencil_spectrum",
      bench::median_seconds(repeats,
                            [&] { (void)analyse::pencil_spectrum(fue, be, s.identity_mass(), finite, with_vectors); }),
      0);
  row(fmt::format("dgeev alone, {} x {}, eigenvalues only", finite, finite), t_dgeev, 0);
  row(fmt::format("dgeev alone, {} x {}, with eigenvectors", finite, finite),
      bench::median_seconds(repeats, [&] { (void)dense::eigen(square, true); }), 0);
  return 0;
}
