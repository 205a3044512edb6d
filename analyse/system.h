#pragma once
/// \file The system interface of the continuation engine: B(u, p) u' = F(u, p).
///
/// The engine knows nothing of landing gears. It sees a `System`: a state dimension, named
/// parameters, the right-hand side F, its exact Jacobians F_u and F_p, the mass pencil B
/// (possibly singular: differential-algebraic systems), and the derivatives that
/// minimally augmented systems and normal forms need. `AutoDiffSystem<Model>` builds all of
/// these from one templated residual by forward-mode automatic differentiation (dual.h),
/// using a column colouring of a declared sparsity pattern so that sparse Jacobians cost a
/// few residual evaluations. See docs/continuation.md for a complete example.

#include "analyse/dual.h"
#include "analyse/tape.h"
#include "io/eigen_types.h"

#include <Eigen/Dense>
#include <Eigen/Sparse>

#include <algorithm>
#include <complex>
#include <concepts>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace shimmy::analyse {

using Complex = std::complex<double>;
using CVector = Eigen::VectorXcd;
using CMatrix = Eigen::MatrixXcd;
using SparseMatrix = shimmy::SparseMatrix;
using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;

/// Abstract descriptor system B(u, p) u' = F(u, p).
class System {
 public:
  virtual ~System() = default;

  [[nodiscard]] virtual int dimension() const = 0;
  [[nodiscard]] virtual const std::vector<std::string>& parameter_names() const = 0;
  [[nodiscard]] int parameter_count() const { return static_cast<int>(parameter_names().size()); }
  /// Index of a named parameter; throws InputError naming the known ones.
  [[nodiscard]] int parameter_index(const std::string& name) const;
  /// Whether F_u is best treated as sparse (a pattern was declared and it is sparse).
  [[nodiscard]] virtual bool is_sparse() const = 0;
  /// True when B is the identity (an explicit ODE).
  [[nodiscard]] virtual bool identity_mass() const = 0;
  /// Number of finite eigenvalues of the pencil (F_u, B) if the system knows it (e.g. a
  /// constrained multibody model), otherwise -1. Used to discard the spurious large
  /// eigenvalues that perturbed infinite Jordan blocks of index-3 systems produce.
  [[nodiscard]] virtual int finite_eigenvalue_count() const { return -1; }

  virtual void residual(const Vector& u, const Vector& p, Vector& f) const = 0;
  /// F_u (n x n, sparse storage even for dense systems) and, if fp is given, F_p (n x np).
  virtual void jacobian(const Vector& u, const Vector& p, SparseMatrix& fu, Matrix* fp) const = 0;
  /// F_u and the columns `free` of F_p (n x free.size(), in that order): what an augmented
  /// system with those free parameters needs. The default forms the whole F_p.
  virtual void jacobian_free(const Vector& u, const Vector& p, const std::vector<int>& free, SparseMatrix& fu,
                             Matrix& fp) const;
  /// The mass matrix B(u, p).
  [[nodiscard]] virtual SparseMatrix mass(const Vector& u, const Vector& p) const = 0;
  /// B(u, p) z without the matrix (a DAE integrator's residual B u' - F): the default
  /// multiplies `mass`; AutoDiffSystem evaluates the model's product once.
  [[nodiscard]] virtual Vector mass_times(const Vector& u, const Vector& p, const Vector& z) const {
    return mass(u, p) * z;
  }
  /// F(u, p) and the directional derivatives F_u(u, p) x, F_u(u, p) y: what a residual
  /// that applies F_u to a vector needs (the minimally augmented Hopf system's, solved by
  /// iterative refinement). The default forms F_u; `cheap_jacobian_times` says whether
  /// the system does better (AutoDiffSystem: one second-order forward pass, without F_u).
  virtual void jacobian_times(const Vector& u, const Vector& p, const Vector& x, const Vector& y, Vector& f, Vector& fx,
                              Vector& fy) const;
  [[nodiscard]] virtual bool cheap_jacobian_times() const { return false; }
  /// Derivatives of the directional derivatives F_u(u,p) x_k (k = 1, 2) with respect to u
  /// (sparse, pattern of F_u) and p (dense), and likewise of B(u,p) x_k when B is not
  /// constant (hb_* left empty otherwise). These give the exact Newton matrix of minimally
  /// augmented systems.
  struct SecondDerivatives {
    SparseMatrix hf_u[2];
    Matrix hf_p[2];
    SparseMatrix hb_u[2];
    Matrix hb_p[2];
    bool mass_varies = false;
  };
  virtual void second_derivatives(const Vector& u, const Vector& p, const Vector& x1, const Vector& x2,
                                  SecondDerivatives& out) const = 0;
  /// The same second derivatives contracted on the left with y_1, y_2: for s, k in {0, 1},
  /// fu[s][k] = (d(F_u x_k)/du)^T y_s and fp[s][k] = (d(F_u x_k)/dp)^T y_s, and bu, bp the
  /// same of B(u, p) x_k (left empty when B is constant). These are the rows of the
  /// minimally augmented Newton matrices (g_u = -w^H d(M v)/du). The default contracts
  /// `second_derivatives`; AutoDiffSystem gets them by one reverse sweep (tape.h) instead
  /// of building the matrices.
  struct SecondDerivativeRows {
    Vector fu[2][2], fp[2][2], bu[2][2], bp[2][2];
    bool mass_varies = false;
  };
  virtual void second_derivative_rows(const Vector& u, const Vector& p, const Vector& x1, const Vector& x2,
                                      const Vector& y1, const Vector& y2, SecondDerivativeRows& out) const;
  /// Symmetric bilinear form B(x, y) = d^2/ds dt F(u + s x + t y, p) and trilinear form
  /// C(x, y, z) of F, for normal forms.
  [[nodiscard]] virtual Vector bilinear(const Vector& u, const Vector& p, const Vector& x, const Vector& y) const = 0;
  [[nodiscard]] virtual Vector trilinear(const Vector& u, const Vector& p, const Vector& x, const Vector& y,
                                         const Vector& z) const = 0;
  /// d(B(u, p) z)/du (sparse, pattern of F_u): the mass term of a DAE integrator's Newton
  /// matrix. Empty (0 x 0) when B is constant (the default).
  virtual void mass_jacobian(const Vector& /*u*/, const Vector& /*p*/, const Vector& /*z*/, SparseMatrix& out) const {
    out.resize(0, 0);
  }
  /// Directional derivatives of the mass pencil applied to z, for normal forms of systems
  /// whose B depends on u: d/ds B(u + s x) z and d^2/ds dt B(u + s x + t y) z. Zero when B
  /// is constant (the default).
  [[nodiscard]] virtual Vector mass_derivative(const Vector& u, const Vector& /*p*/, const Vector& /*x*/,
                                               const Vector& /*z*/) const {
    return Vector::Zero(u.size());
  }
  [[nodiscard]] virtual Vector mass_second_derivative(const Vector& u, const Vector& /*p*/, const Vector& /*x*/,
                                                      const Vector& /*y*/, const Vector& /*z*/) const {
    return Vector::Zero(u.size());
  }
};

/// A model the AD adapter accepts: a dimension, parameter names and a templated residual.
/// Optionally `mass_times(u, p, z, out)` (out = B(u,p) z; identity when absent),
/// `sparsity()` (the (row, col) entries that F_u, B and d(B z)/du may have) and
/// `finite_eigenvalue_count()`.
template <typename M>
concept ResidualModel = requires(const M& m, std::span<const double> x, std::span<double> f) {
  { m.dimension() } -> std::convertible_to<int>;
  { m.parameter_names() } -> std::convertible_to<std::vector<std::string>>;
  m.template rhs<double>(x, x, f);
};

template <typename M>
concept HasMass = requires(const M& m, std::span<const double> x, std::span<double> f) {
  m.template mass_times<double>(x, x, x, f);
};
template <typename M>
concept HasSparsity = requires(const M& m) {
  { m.sparsity() } -> std::convertible_to<std::vector<std::pair<int, int>>>;
};
/// The entries B(u, p) may have (without it, B is coloured like F_u).
template <typename M>
concept HasMassSparsity = requires(const M& m) {
  { m.mass_sparsity() } -> std::convertible_to<std::vector<std::pair<int, int>>>;
};
template <typename M>
concept HasFiniteCount = requires(const M& m) {
  { m.finite_eigenvalue_count() } -> std::convertible_to<int>;
};

/// Column colouring of a sparsity pattern: columns in one colour share no row, so one AD
/// lane recovers all of them at once (Curtis-Powell-Reid).
struct Coloring {
  int colors = 0;
  std::vector<int> color_of_column;
  SparseMatrix pattern;  // structure of F_u with unit values
};
[[nodiscard]] Coloring color_columns(int n, const std::vector<std::pair<int, int>>& entries);

/// Builds a `System` from a `ResidualModel` by forward-mode automatic differentiation.
/// Chunk: the lanes of a forward pass. 12 on the nose gear: F_u's 133 colours in 12 passes
/// take 0.74-0.77 of the time of 17 passes of 8 (and 0.9 of 9 passes of 16),
/// bench_derivatives.
template <ResidualModel Model, int Chunk = 12>
class AutoDiffSystem final : public System {
 public:
  /// The lanes of second_derivatives' passes (the nested duals' outer width).
  static constexpr int k_hessian_lanes = 8;
  explicit AutoDiffSystem(Model model) : model_(std::move(model)) {
    n_ = model_.dimension();
    names_ = model_.parameter_names();
    std::vector<std::pair<int, int>> entries;
    if constexpr (HasSparsity<Model>) {
      entries = model_.sparsity();
      sparse_ = static_cast<double>(entries.size()) < 0.25 * double(n_) * double(n_);
    }
    if (entries.empty()) {
      sparse_ = false;
      entries.reserve(std::size_t(n_) * std::size_t(n_));
      for (int j = 0; j < n_; ++j)
        for (int i = 0; i < n_; ++i) entries.emplace_back(i, j);
    }
    coloring_ = color_columns(n_, entries);
    // B z couples only the states of one body (its mass matrix), so B's own pattern takes
    // far fewer colours than F_u's: 2 passes instead of 12 on the nose gear.
    if constexpr (HasMass<Model> && HasMassSparsity<Model>)
      mass_coloring_ = color_columns(n_, model_.mass_sparsity());
    else
      mass_coloring_ = coloring_;
  }

  [[nodiscard]] const Model& model() const { return model_; }
  [[nodiscard]] int dimension() const override { return n_; }
  [[nodiscard]] const std::vector<std::string>& parameter_names() const override { return names_; }
  [[nodiscard]] bool is_sparse() const override { return sparse_; }
  [[nodiscard]] bool identity_mass() const override { return !HasMass<Model>; }
  [[nodiscard]] int finite_eigenvalue_count() const override {
    if constexpr (HasFiniteCount<Model>) return model_.finite_eigenvalue_count();
    return -1;
  }
  [[nodiscard]] int colors() const { return coloring_.colors; }

  void residual(const Vector& u, const Vector& p, Vector& f) const override {
    f.resize(n_);
    model_.template rhs<double>(span(u), span(p), std::span<double>(f.data(), n_));
  }

  void jacobian(const Vector& u, const Vector& p, SparseMatrix& fu, Matrix* fp) const override {
    colour_passes(u, p, fu, {}, nullptr);
    if (fp) {
      using D = Dual<double, Chunk>;
      std::vector<D> ud(n_), pd(p.size()), fd(n_);
      fp->setZero(n_, p.size());
      for (int k0 = 0; k0 < p.size(); k0 += Chunk) {
        for (int i = 0; i < n_; ++i) ud[i] = D(u[i]);
        for (int k = 0; k < p.size(); ++k) {
          pd[k] = D(p[k]);
          if (k >= k0 && k < k0 + Chunk) pd[k].d[k - k0] = 1.0;
        }
        model_.template rhs<D>(ud, pd, fd);
        for (int k = k0; k < std::min<int>(k0 + Chunk, p.size()); ++k)
          for (int i = 0; i < n_; ++i) (*fp)(i, k) = fd[i].d[k - k0];
      }
    }
  }

  /// The free parameters ride in the lanes the last colour pass leaves unused (the nose
  /// gear's 133 colours leave 11 of 12): F_p's own pass, one in 13, is saved.
  void jacobian_free(const Vector& u, const Vector& p, const std::vector<int>& free, SparseMatrix& fu,
                     Matrix& fp) const override {
    const int nf = static_cast<int>(free.size());
    const int lane0 = coloring_.colors % Chunk;  // the first unused lane of the last pass
    if (nf == 0 || lane0 == 0 || lane0 + nf > Chunk) {
      System::jacobian_free(u, p, free, fu, fp);
      return;
    }
    colour_passes(u, p, fu, free, &fp);
  }

  [[nodiscard]] SparseMatrix mass(const Vector& u, const Vector& p) const override {
    SparseMatrix b(n_, n_);
    if constexpr (!HasMass<Model>) {
      b.setIdentity();
    } else {
      using D = Dual<double, Chunk>;
      std::vector<D> zd(n_), od(n_);
      b = mass_coloring_.pattern;
      const Vector zero = Vector::Zero(n_);
      const std::vector<D> ud = lift<D>(u), pd = lift<D>(p);
      for (int c0 = 0; c0 < mass_coloring_.colors; c0 += Chunk) {
        seed_colors<double>(zero, c0, zd, mass_coloring_);
        model_.template mass_times<D>(ud, pd, zd, od);
        scatter_colors(
            c0, od, b, [](const double& x) { return x; }, mass_coloring_);
      }
      b.prune(0.0);
    }
    return b;
  }

  [[nodiscard]] Vector mass_times(const Vector& u, const Vector& p, const Vector& z) const override {
    if constexpr (!HasMass<Model>) {
      return z;
    } else {
      Vector out(n_);
      model_.template mass_times<double>(span(u), span(p), span(z), std::span<double>(out.data(), n_));
      return out;
    }
  }

  void mass_jacobian(const Vector& u, const Vector& p, const Vector& z, SparseMatrix& out) const override {
    if constexpr (!HasMass<Model>) {
      out.resize(0, 0);
    } else {
      // Coloured like F_u: the pattern holds the entries d(B z)/du may have.
      using D = Dual<double, Chunk>;
      std::vector<D> ud(n_), od(n_);
      const std::vector<D> pd = lift<D>(p), zd = lift<D>(z);
      out = coloring_.pattern;
      for (int c0 = 0; c0 < coloring_.colors; c0 += Chunk) {
        seed_colors<double>(u, c0, ud);
        model_.template mass_times<D>(ud, pd, zd, od);
        scatter_colors(c0, od, out, [](const double& x) { return x; });
      }
    }
  }

  void second_derivatives(const Vector& u, const Vector& p, const Vector& x1, const Vector& x2,
                          SecondDerivatives& out) const override {
    // The whole second derivative, by nested duals: the reference the reverse sweep is
    // checked against, in passes of 8 colours whatever Chunk (one instantiation of the
    // model's residual in these numbers).
    constexpr int W = k_hessian_lanes;
    using I = Dual<double, 2>;
    using D = Dual<I, W>;
    const int np = static_cast<int>(p.size());
    std::vector<I> ui(n_);
    for (int i = 0; i < n_; ++i) {
      ui[i].v = u[i];
      ui[i].d = {x1[i], x2[i]};
    }
    std::vector<D> ud(n_), pd(np), fd(n_), zd(n_), bd(n_);
    for (int k = 0; k < 2; ++k) {
      out.hf_u[k] = coloring_.pattern;
      out.hf_p[k].setZero(n_, np);
    }
    out.mass_varies = HasMass<Model>;
    if constexpr (HasMass<Model>) {
      for (int k = 0; k < 2; ++k) {
        out.hb_u[k] = coloring_.pattern;
        out.hb_p[k].setZero(n_, np);
      }
    }
    // B(u) x_k is linear in x: seed the inner lanes of z with x_k and u with plain values.
    auto mass_pass = [&](std::vector<D>& uu, std::vector<D>& pp) {
      if constexpr (HasMass<Model>) {
        for (int i = 0; i < n_; ++i) {
          zd[i] = D(I(0.0));
          zd[i].v.d = {x1[i], x2[i]};
        }
        model_.template mass_times<D>(uu, pp, zd, bd);
      }
    };
    for (int c0 = 0; c0 < coloring_.colors; c0 += W) {
      for (int i = 0; i < n_; ++i) {
        ud[i] = D(ui[i]);
        const int lane = coloring_.color_of_column[i] - c0;
        if (lane >= 0 && lane < W) ud[i].d[lane] = I(1.0);
      }
      for (int k = 0; k < np; ++k) pd[k] = D(I(p[k]));
      model_.template rhs<D>(ud, pd, fd);
      for (int k = 0; k < 2; ++k) scatter_colors(c0, fd, out.hf_u[k], [k](const I& x) { return x.d[k]; });
      if constexpr (HasMass<Model>) {
        // u carries no inner seed for the mass pass: only z does.
        for (int i = 0; i < n_; ++i) ud[i].v = I(u[i]);
        mass_pass(ud, pd);
        for (int k = 0; k < 2; ++k) scatter_colors(c0, bd, out.hb_u[k], [k](const I& x) { return x.d[k]; });
      }
    }
    for (int k0 = 0; k0 < np; k0 += W) {
      for (int i = 0; i < n_; ++i) ud[i] = D(ui[i]);
      for (int k = 0; k < np; ++k) {
        pd[k] = D(I(p[k]));
        if (k >= k0 && k < k0 + W) pd[k].d[k - k0] = I(1.0);
      }
      model_.template rhs<D>(ud, pd, fd);
      for (int k = k0; k < std::min(k0 + W, np); ++k)
        for (int i = 0; i < n_; ++i)
          for (int m = 0; m < 2; ++m) out.hf_p[m](i, k) = fd[i].d[k - k0].d[m];
      if constexpr (HasMass<Model>) {
        for (int i = 0; i < n_; ++i) ud[i] = D(I(u[i]));
        mass_pass(ud, pd);
        for (int k = k0; k < std::min(k0 + W, np); ++k)
          for (int i = 0; i < n_; ++i)
            for (int m = 0; m < 2; ++m) out.hb_p[m](i, k) = bd[i].d[k - k0].d[m];
      }
    }
  }

  void second_derivative_rows(const Vector& u, const Vector& p, const Vector& x1, const Vector& x2, const Vector& y1,
                              const Vector& y2, SecondDerivativeRows& out) const override {
    // Forward over reverse: the inputs' two lanes carry x_1, x_2, the sweep's two seeds are
    // y_1, y_2; input k's adjoint for seed s is d/du_k (y_s^T F) with lanes y_s^T d(F_u x)/du_k.
    using I = Dual<double, 2>;
    using R = Taped<I>;
    using Seeds = std::vector<std::pair<int, std::array<I, 2>>>;
    thread_local Tape<I> tape;
    const int np = static_cast<int>(p.size());
    std::vector<R> ud(n_), pd(np), fd(n_);
    auto seeds_of = [&](const std::vector<R>& out_d) {
      Seeds seeds;
      seeds.reserve(n_);
      for (int i = 0; i < n_; ++i)
        if (out_d[i].index >= 0) seeds.push_back({out_d[i].index, {I(y1[i]), I(y2[i])}});
      return seeds;
    };
    auto rows = [&](const auto& adjoints, Vector(&on_u)[2][2], Vector(&on_p)[2][2]) {
      for (int s = 0; s < 2; ++s)
        for (int k = 0; k < 2; ++k) {
          on_u[s][k].resize(n_);
          on_p[s][k].resize(np);
          for (int j = 0; j < n_; ++j) on_u[s][k][j] = adjoints[j][s].d[k];
          for (int j = 0; j < np; ++j) on_p[s][k][j] = adjoints[n_ + j][s].d[k];
        }
    };
    {
      TapeRecording<I> recording(tape);
      for (int i = 0; i < n_; ++i) {
        I v(u[i]);
        v.d = {x1[i], x2[i]};
        ud[i] = tape.input(v);
      }
      for (int k = 0; k < np; ++k) pd[k] = tape.input(I(p[k]));
      model_.template rhs<R>(ud, pd, fd);
      rows(tape.template sweep<2>(seeds_of(fd)), out.fu, out.fp);
    }
    out.mass_varies = HasMass<Model>;
    if constexpr (HasMass<Model>) {
      // B(u) x_k is linear in x: the lanes of z carry x_k, u and p only values.
      TapeRecording<I> recording(tape);
      std::vector<R> zd(n_), bd(n_);
      for (int i = 0; i < n_; ++i) {
        ud[i] = tape.input(I(u[i]));
        I z(0.0);
        z.d = {x1[i], x2[i]};
        zd[i] = R(z);
      }
      for (int k = 0; k < np; ++k) pd[k] = tape.input(I(p[k]));
      model_.template mass_times<R>(ud, pd, zd, bd);
      rows(tape.template sweep<2>(seeds_of(bd)), out.bu, out.bp);
    }
  }

  [[nodiscard]] bool cheap_jacobian_times() const override { return true; }
  void jacobian_times(const Vector& u, const Vector& p, const Vector& x, const Vector& y, Vector& f, Vector& fx,
                      Vector& fy) const override {
    // One first-order pass in two directions (3 numbers a value, where the second-order
    // pass of `bilinear` carries 4 and their products).
    using D = Dual<double, 2>;
    std::vector<D> ud(n_), pd(p.size()), fd(n_);
    for (int i = 0; i < n_; ++i) {
      ud[i] = D(u[i]);
      ud[i].d = {x[i], y[i]};
    }
    for (int k = 0; k < p.size(); ++k) pd[k] = D(p[k]);
    model_.template rhs<D>(ud, pd, fd);
    f.resize(n_);
    fx.resize(n_);
    fy.resize(n_);
    for (int i = 0; i < n_; ++i) {
      f[i] = fd[i].v;
      fx[i] = fd[i].d[0];
      fy[i] = fd[i].d[1];
    }
  }

  [[nodiscard]] Vector bilinear(const Vector& u, const Vector& p, const Vector& x, const Vector& y) const override {
    const auto fd = second_order_pass(u, p, x, y);
    Vector r(n_);
    for (int i = 0; i < n_; ++i) r[i] = fd[i].d[0].d[0];
    return r;
  }

  [[nodiscard]] Vector mass_derivative(const Vector& u, const Vector& p, const Vector& x,
                                       const Vector& z) const override {
    if constexpr (!HasMass<Model>) {
      return Vector::Zero(n_);
    } else {
      using D = Dual<double, 1>;
      std::vector<D> ud(n_), pd(p.size()), zd(n_), od(n_);
      for (int i = 0; i < n_; ++i) {
        ud[i] = D(u[i]);
        ud[i].d[0] = x[i];
        zd[i] = D(z[i]);
      }
      for (int k = 0; k < p.size(); ++k) pd[k] = D(p[k]);
      model_.template mass_times<D>(ud, pd, zd, od);
      Vector r(n_);
      for (int i = 0; i < n_; ++i) r[i] = od[i].d[0];
      return r;
    }
  }

  [[nodiscard]] Vector mass_second_derivative(const Vector& u, const Vector& p, const Vector& x, const Vector& y,
                                              const Vector& z) const override {
    if constexpr (!HasMass<Model>) {
      return Vector::Zero(n_);
    } else {
      using D = Dual<Dual<double, 1>, 1>;
      std::vector<D> ud(n_), pd(p.size()), zd(n_), od(n_);
      for (int i = 0; i < n_; ++i) {
        ud[i] = D(Dual<double, 1>(u[i]));
        ud[i].v.d[0] = x[i];
        ud[i].d[0] = Dual<double, 1>(y[i]);
        zd[i] = D(Dual<double, 1>(z[i]));
      }
      for (int k = 0; k < p.size(); ++k) pd[k] = D(Dual<double, 1>(p[k]));
      model_.template mass_times<D>(ud, pd, zd, od);
      Vector r(n_);
      for (int i = 0; i < n_; ++i) r[i] = od[i].d[0].d[0];
      return r;
    }
  }

  [[nodiscard]] Vector trilinear(const Vector& u, const Vector& p, const Vector& x, const Vector& y,
                                 const Vector& z) const override {
    using D1 = Dual<double, 1>;
    using D2 = Dual<D1, 1>;
    using D3 = Dual<D2, 1>;
    std::vector<D3> ud(n_), pd(p.size()), fd(n_);
    for (int i = 0; i < n_; ++i) {
      D1 a(u[i]);
      a.d[0] = x[i];
      D2 b(a);
      b.d[0] = D1(y[i]);
      D3 c(b);
      c.d[0] = D2(D1(z[i]));
      ud[i] = c;
    }
    for (int k = 0; k < p.size(); ++k) pd[k] = D3(D2(D1(p[k])));
    model_.template rhs<D3>(ud, pd, fd);
    Vector r(n_);
    for (int i = 0; i < n_; ++i) r[i] = fd[i].d[0].d[0].d[0];
    return r;
  }

 private:
  /// F at u + s x + t y to second order in (s, t): F, F_u x (inner lanes), F_u y and
  /// F_uu(x, y) (outer lanes), one pass for the bilinear form.
  [[nodiscard]] std::vector<Dual<Dual<double, 1>, 1>> second_order_pass(const Vector& u, const Vector& p,
                                                                        const Vector& x, const Vector& y) const {
    using D = Dual<Dual<double, 1>, 1>;
    std::vector<D> ud(n_), pd(p.size()), fd(n_);
    for (int i = 0; i < n_; ++i) {
      ud[i] = D(Dual<double, 1>(u[i]));
      ud[i].v.d[0] = x[i];
      ud[i].d[0] = Dual<double, 1>(y[i]);
    }
    for (int k = 0; k < p.size(); ++k) pd[k] = D(Dual<double, 1>(p[k]));
    model_.template rhs<D>(ud, pd, fd);
    return fd;
  }
  static std::span<const double> span(const Vector& v) { return {v.data(), std::size_t(v.size())}; }
  template <typename D>
  static std::vector<D> lift(const Vector& v) {
    std::vector<D> r(v.size());
    for (int i = 0; i < v.size(); ++i) r[i] = D(v[i]);
    return r;
  }
  template <typename Inner, typename D>
  void seed_colors(const Vector& x, int c0, std::vector<D>& xd) const {
    seed_colors<Inner>(x, c0, xd, coloring_);
  }
  /// F_u by one forward pass per Chunk colours; with `fp`, also the columns `free` of F_p
  /// (n x free.size()) from the lanes the last pass leaves unused, which must hold them.
  void colour_passes(const Vector& u, const Vector& p, SparseMatrix& fu, const std::vector<int>& free,
                     Matrix* fp) const {
    using D = Dual<double, Chunk>;
    std::vector<D> ud(n_), pd(p.size()), fd(n_);
    const int nf = static_cast<int>(free.size());
    const int lane0 = coloring_.colors % Chunk;  // the first unused lane of the last pass
    const int last = coloring_.colors - lane0;   // the first colour of the last pass
    fu = coloring_.pattern;
    if (fp) fp->resize(n_, nf);
    for (int c0 = 0; c0 < coloring_.colors; c0 += Chunk) {
      seed_colors<double>(u, c0, ud);  // lanes past the last colour stay zero
      for (int k = 0; k < p.size(); ++k) pd[k] = D(p[k]);
      const bool lanes = fp && c0 == last;
      if (lanes)
        for (int k = 0; k < nf; ++k) pd[free[k]].d[lane0 + k] = 1.0;
      model_.template rhs<D>(ud, pd, fd);
      scatter_colors(c0, fd, fu, [](const double& x) { return x; });
      if (lanes)
        for (int k = 0; k < nf; ++k)
          for (int i = 0; i < n_; ++i) (*fp)(i, k) = fd[i].d[lane0 + k];
    }
  }
  template <typename Inner, typename D>
  void seed_colors(const Vector& x, int c0, std::vector<D>& xd, const Coloring& coloring) const {
    for (int i = 0; i < n_; ++i) {
      xd[i] = D(x[i]);
      const int lane = coloring.color_of_column[i] - c0;
      if (lane >= 0 && lane < static_cast<int>(std::tuple_size_v<decltype(D::d)>)) xd[i].d[lane] = Inner(1.0);
    }
  }
  /// Writes lane (colour - c0) of row i into entry (i, j) of the pattern for every column j
  /// of that colour.
  template <typename D, typename Pick>
  void scatter_colors(int c0, const std::vector<D>& fd, SparseMatrix& m, Pick pick) const {
    scatter_colors(c0, fd, m, pick, coloring_);
  }
  template <typename D, typename Pick>
  void scatter_colors(int c0, const std::vector<D>& fd, SparseMatrix& m, Pick pick, const Coloring& coloring) const {
    for (int j = 0; j < n_; ++j) {
      const int lane = coloring.color_of_column[j] - c0;
      if (lane < 0 || lane >= static_cast<int>(std::tuple_size_v<decltype(D::d)>)) continue;
      for (SparseMatrix::InnerIterator it(m, j); it; ++it) it.valueRef() = pick(fd[it.row()].d[lane]);
    }
  }

  Model model_;
  int n_ = 0;
  std::vector<std::string> names_;
  bool sparse_ = false;
  Coloring coloring_;
  Coloring mass_coloring_;  // of B's own pattern (z -> B z)
};

}  // namespace shimmy::analyse
