// Automatic differentiation against finite differences: F_u, F_p, the mass pencil, the
// second derivatives that minimally augmented systems use, and the multilinear forms of
// normal forms. Colouring of a sparse pattern must reproduce the dense Jacobian exactly.
#include "analyse/demos.h"
#include "analyse/derivative_check.h"
#include "analyse/system.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

namespace shimmy::analyse {
namespace {

Vector random_vector(int n, unsigned seed, double scale = 1.0) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> d(-scale, scale);
  Vector v(n);
  for (int i = 0; i < n; ++i) v[i] = d(gen);
  return v;
}

template <typename Model>
void check_model(const Model& model, const Vector& u, const Vector& p) {
  AutoDiffSystem<Model> s(model);
  const int n = s.dimension();
  // F_u and F_p against central differences of the residual, entry by entry on the scale
  // of each row.
  const JacobianCheck jc = check_jacobian(s, u, p, {.tolerance = 1e-8});
  EXPECT_TRUE(jc.fu.ok) << "F_u " << jc.fu.describe();
  EXPECT_TRUE(jc.fp.ok) << "F_p " << jc.fp.describe();

  // d(F_u x)/du and d(F_u x)/dp against differences of the exact Jacobian.
  const Vector x1 = random_vector(n, 11), x2 = random_vector(n, 12);
  System::SecondDerivatives h;
  s.second_derivatives(u, p, x1, x2, h);
  for (int k = 0; k < 2; ++k) {
    const Vector& x = k == 0 ? x1 : x2;
    auto fu_times_x = [&](const Vector& uu, const Vector& pp) {
      SparseMatrix j;
      s.jacobian(uu, pp, j, nullptr);
      return Vector(j * x);
    };
    const DerivativeCheck hu = check_derivatives([&](const Vector& uu) { return fu_times_x(uu, p); }, u,
                                                 Matrix(h.hf_u[k]), {.tolerance = 1e-7});
    const DerivativeCheck hp =
        check_derivatives([&](const Vector& pp) { return fu_times_x(u, pp); }, p, h.hf_p[k], {.tolerance = 1e-7});
    EXPECT_TRUE(hu.ok) << "lane " << k << ": d(F_u x)/du " << hu.describe();
    EXPECT_TRUE(hp.ok) << "lane " << k << ": d(F_u x)/dp " << hp.describe();
  }

  // B z without the matrix equals the matrix times z.
  const Vector bz = s.mass_times(u, p, x1), bz_matrix = s.mass(u, p) * x1;
  EXPECT_LE((bz - bz_matrix).lpNorm<Eigen::Infinity>(), 1e-14 * (1.0 + bz_matrix.lpNorm<Eigen::Infinity>()));

  // The Newton rows y_s^T d(F_u x_k)/dz by one reverse sweep equal the contractions of
  // the forward-mode second derivatives just checked (the System default), mass terms too.
  const Vector y1 = random_vector(n, 15), y2 = random_vector(n, 16);
  System::SecondDerivativeRows reverse, forward;
  s.second_derivative_rows(u, p, x1, x2, y1, y2, reverse);
  s.System::second_derivative_rows(u, p, x1, x2, y1, y2, forward);
  ASSERT_EQ(reverse.mass_varies, forward.mass_varies);
  auto expect_rows_equal = [](const Vector(&a)[2][2], const Vector(&b)[2][2], const char* what) {
    for (int i = 0; i < 2; ++i)
      for (int k = 0; k < 2; ++k) {
        ASSERT_EQ(a[i][k].size(), b[i][k].size()) << what;
        EXPECT_LE((a[i][k] - b[i][k]).lpNorm<Eigen::Infinity>(), 1e-12 * (1.0 + b[i][k].lpNorm<Eigen::Infinity>()))
            << what << " seed " << i << " lane " << k;
      }
  };
  expect_rows_equal(reverse.fu, forward.fu, "d(F_u x)/du");
  expect_rows_equal(reverse.fp, forward.fp, "d(F_u x)/dp");
  if (forward.mass_varies) {
    expect_rows_equal(reverse.bu, forward.bu, "d(B x)/du");
    expect_rows_equal(reverse.bp, forward.bp, "d(B x)/dp");
  }

  // Bilinear form: B(x, y) = d/dt F_u(u + t y) x; symmetric.
  const Vector y = random_vector(n, 13), z = random_vector(n, 14);
  const double e = 1e-6;
  SparseMatrix ja, jb;
  s.jacobian(u + e * y, p, ja, nullptr);
  s.jacobian(u - e * y, p, jb, nullptr);
  const Vector bxy_fd = (ja * x1 - jb * x1) / (2 * e);
  const Vector bxy = s.bilinear(u, p, x1, y);
  EXPECT_LT((bxy - bxy_fd).norm() / std::max(1.0, bxy_fd.norm()), 1e-7);
  EXPECT_LT((bxy - s.bilinear(u, p, y, x1)).norm(), 1e-12 * std::max(1.0, bxy.norm()));
  // Trilinear form: C(x, y, z) = d/dt B(u + t z)(x, y).
  const Vector cfd = (s.bilinear(u + e * z, p, x1, y) - s.bilinear(u - e * z, p, x1, y)) / (2 * e);
  const Vector c = s.trilinear(u, p, x1, y, z);
  EXPECT_LT((c - cfd).norm() / std::max(1.0, cfd.norm()), 1e-6);
  EXPECT_LT((c - s.trilinear(u, p, z, x1, y)).norm(), 1e-11 * std::max(1.0, c.norm()));
}

TEST(DerivativeCheck, AWrongEntryInASmallRowIsFoundWhereAWholeMatrixNormWouldMissIt) {
  // Rows of the scales of a gear's residual: an angle row (1e-4) and a force row (1e5).
  auto f = [](const Vector& x) {
    return Vector{{1e-4 * std::sin(x[0]) * x[1], 1e5 * (x[0] * x[0] + std::exp(0.1 * x[1]))}};
  };
  const Vector x{{0.3, 2.0}};
  Matrix j{{1e-4 * std::cos(x[0]) * x[1], 1e-4 * std::sin(x[0])}, {1e5 * 2 * x[0], 1e5 * 0.1 * std::exp(0.1 * x[1])}};
  const DerivativeCheck good = check_derivatives(f, x, j);
  EXPECT_TRUE(good.ok) << good.describe();
  EXPECT_LT(good.max_error, 1e-8);
  j(0, 1) *= 1.01;  // 1 % wrong, 1e-6 in absolute terms: nothing against the force row
  // A tolerance on the whole matrix (1e-8, what the hand-written checks used) would pass it.
  EXPECT_LT((j - good.numeric_jacobian).norm() / j.norm(), 1e-8);
  const DerivativeCheck bad = check_derivatives(f, x, j);
  EXPECT_FALSE(bad.ok);
  EXPECT_EQ(bad.row, 0);
  EXPECT_EQ(bad.col, 1);
  // 1 % of entry (0, 1) against its row's scale, entry (0, 0).
  EXPECT_NEAR(bad.max_error, 0.01 * std::sin(x[0]) / (std::cos(x[0]) * x[1]), 1e-6) << bad.describe();
  EXPECT_NE(bad.describe().find("entry (0, 1)"), std::string::npos) << bad.describe();
}

TEST(AutoDiff, JacobiansAndMultilinearFormsMatchFiniteDifferences) {
  check_model(demos::AB{}, Vector{{0.3, 1.2}}, Vector{{0.12, 14.0, 3.0}});
  check_model(demos::Lorenz{}, Vector{{1.5, -0.7, 20.0}}, Vector{{24.0, 10.0, 8.0 / 3.0}});
  check_model(demos::PendulumMinimal{}, Vector{{0.4, -0.3}}, Vector{{0.2, 2.0, 0.8, 9.81, 0.1, 0.5}});
  check_model(demos::PendulumCartesian{}, Vector{{0.3, -0.7, 0.2, 0.1, 12.0}}, Vector{{0.2, 2.0, 0.8, 9.81, 0.1, 0.5}});
  demos::Brusselator br{.cells = 7};
  const auto p = demos::Brusselator::default_parameters(7, 5.3);
  Vector u = random_vector(14, 5, 0.5).array() + 2.0;
  check_model(br, u, Eigen::Map<const Vector>(p.data(), p.size()));
}

/// The Brusselator without its sparsity declaration: the dense AD path.
struct BrusselatorNoPattern {
  demos::Brusselator inner;
  int dimension() const { return inner.dimension(); }
  std::vector<std::string> parameter_names() const { return inner.parameter_names(); }
  template <typename T>
  void rhs(std::span<const T> x, std::span<const T> p, std::span<T> f) const {
    inner.rhs<T>(x, p, f);
  }
};

TEST(AutoDiff, ColouredSparseJacobianEqualsDenseJacobian) {
  const int cells = 60;
  AutoDiffSystem<demos::Brusselator> sparse(demos::Brusselator{.cells = cells});
  AutoDiffSystem<BrusselatorNoPattern> dense(BrusselatorNoPattern{demos::Brusselator{.cells = cells}});
  EXPECT_TRUE(sparse.is_sparse());
  EXPECT_FALSE(dense.is_sparse());
  // A band of half-width 3 needs 7 colours, however long the chain.
  EXPECT_EQ(sparse.colors(), 7);
  EXPECT_EQ(dense.colors(), 2 * cells);
  const auto pv = demos::Brusselator::default_parameters(cells, 6.0);
  const Vector p = Eigen::Map<const Vector>(pv.data(), pv.size());
  const Vector u = random_vector(2 * cells, 3, 0.4).array() + 1.5;
  SparseMatrix js, jd;
  Matrix ps, pd;
  sparse.jacobian(u, p, js, &ps);
  dense.jacobian(u, p, jd, &pd);
  EXPECT_EQ((Matrix(js) - Matrix(jd)).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((ps - pd).cwiseAbs().maxCoeff(), 0.0);
}

TEST(AutoDiff, ColumnColouringIsTheGreedyDistanceTwoColouringInNaturalOrder) {
  // Random patterns from sparse to dense rows (up to 150 of 200 entries a row: more colours
  // than one 64-bit word holds) and an arrow matrix: no two columns that share a row have
  // one colour, each column takes the smallest colour its earlier neighbours leave free,
  // and an arrow (a full first row) needs a colour per column.
  for (const int per_row : {2, 12, 60, 150}) {
    const int n = 200;
    std::mt19937 gen(static_cast<unsigned>(per_row));
    std::uniform_int_distribution<int> col(0, n - 1);
    std::vector<std::pair<int, int>> entries;
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < per_row; ++k) entries.emplace_back(i, col(gen));
    const Coloring c = color_columns(n, entries);
    std::vector<std::vector<int>> rows_of(n);
    for (const auto& [i, j] : entries) rows_of[j].push_back(i);
    for (int j = 0; j < n; ++j) rows_of[j].push_back(j);  // the diagonal is always stored
    std::vector<std::vector<bool>> shares(n, std::vector<bool>(n, false));
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        for (int i : rows_of[a])
          if (std::find(rows_of[b].begin(), rows_of[b].end(), i) != rows_of[b].end()) {
            shares[a][b] = true;
            break;
          }
    int colors = 0;
    for (int j = 0; j < n; ++j) {
      std::vector<bool> taken(n, false);
      for (int k = 0; k < j; ++k)
        if (shares[j][k]) {
          EXPECT_NE(c.color_of_column[j], c.color_of_column[k]) << per_row << ": " << j << ", " << k;
          taken[c.color_of_column[k]] = true;
        }
      const int smallest = static_cast<int>(std::find(taken.begin(), taken.end(), false) - taken.begin());
      EXPECT_EQ(c.color_of_column[j], smallest) << per_row << ": column " << j;
      colors = std::max(colors, c.color_of_column[j] + 1);
    }
    EXPECT_EQ(c.colors, colors);
  }
  std::vector<std::pair<int, int>> arrow;
  for (int j = 0; j < 100; ++j) arrow.emplace_back(0, j);
  EXPECT_EQ(color_columns(100, arrow).colors, 100);
}

TEST(AutoDiff, FreeColumnsOfFpInTheLastColourPassEqualTheWholeFp) {
  // 7 colours leave one lane of 8 unused: one free parameter rides in it, two do not fit
  // and take F_p's own pass; 120 colours leave none (the dense path).
  const int cells = 60;
  AutoDiffSystem<demos::Brusselator> sparse(demos::Brusselator{.cells = cells});
  AutoDiffSystem<BrusselatorNoPattern> dense(BrusselatorNoPattern{demos::Brusselator{.cells = cells}});
  const auto pv = demos::Brusselator::default_parameters(cells, 6.0);
  const Vector p = Eigen::Map<const Vector>(pv.data(), pv.size());
  const Vector u = random_vector(2 * cells, 4, 0.4).array() + 1.5;
  SparseMatrix full_fu;
  Matrix full_fp;
  sparse.jacobian(u, p, full_fu, &full_fp);
  ASSERT_GT((full_fp.cwiseAbs().colwise().maxCoeff().array() > 0.0).count(), 1);
  for (const std::vector<int>& free :
       {std::vector<int>{0}, std::vector<int>{3}, std::vector<int>{1, 3}, std::vector<int>{}}) {
    for (const System* s : {static_cast<const System*>(&sparse), static_cast<const System*>(&dense)}) {
      SparseMatrix fu;
      Matrix fp;
      s->jacobian_free(u, p, free, fu, fp);
      EXPECT_EQ((Matrix(fu) - Matrix(full_fu)).cwiseAbs().maxCoeff(), 0.0);
      ASSERT_EQ(fp.rows(), 2 * cells);
      ASSERT_EQ(fp.cols(), static_cast<Eigen::Index>(free.size()));
      for (std::size_t k = 0; k < free.size(); ++k)
        EXPECT_EQ((fp.col(Eigen::Index(k)) - full_fp.col(free[k])).cwiseAbs().maxCoeff(), 0.0) << free[k];
    }
  }
}

TEST(AutoDiff, MassPencilOfTheCartesianPendulum) {
  AutoDiffSystem<demos::PendulumCartesian> s(demos::PendulumCartesian{});
  const Vector p{{0.0, 2.5, 1.0, 9.81, 0.1, 0.5}};
  const Matrix b(s.mass(Vector::Zero(5), p));
  Matrix expected = Matrix::Zero(5, 5);
  expected.diagonal() << 1.0, 1.0, 2.5, 2.5, 0.0;
  EXPECT_EQ((b - expected).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_FALSE(s.identity_mass());
  EXPECT_TRUE(AutoDiffSystem<demos::Lorenz>(demos::Lorenz{}).identity_mass());
}

TEST(AutoDiff, ElementaryFunctionsAndNesting) {
  // d/dx and d2/dx2 of x^2.5 exp(sin x) / (1 + tanh x) at x = 0.7 against closed forms.
  using D1 = Dual<double, 1>;
  using D2 = Dual<D1, 1>;
  const double x0 = 0.7;
  D2 x{D1(x0)};
  x.v.d[0] = 1.0;
  x.d[0] = D1(1.0);
  auto f = [](auto t) {
    using std::exp;
    using std::pow;
    using std::sin;
    using std::tanh;
    return pow(t, 2.5) * exp(sin(t)) / (1.0 + tanh(t));
  };
  const D2 r = f(x);
  const double h = 1e-4;
  const double fd1 = (f(x0 + h) - f(x0 - h)) / (2 * h);
  const double fd2 = (f(x0 + h) - 2 * f(x0) + f(x0 - h)) / (h * h);
  EXPECT_NEAR(r.v.v, f(x0), 1e-15);
  EXPECT_NEAR(r.v.d[0], fd1, 1e-7);
  EXPECT_NEAR(r.d[0].d[0], fd2, 1e-5);
  EXPECT_NEAR(r.d[0].v, r.v.d[0], 1e-14);
}

}  // namespace
}  // namespace shimmy::analyse
