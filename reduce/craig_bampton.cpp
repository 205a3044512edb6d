#include "reduce/craig_bampton.h"

#include "io/error.h"
#include "io/progress.h"
#include "mesh/mass_properties.h"

#include <Eigen/CholmodSupport>
#include <Eigen/Dense>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <functional>
#include <numbers>

namespace shimmy::reduce {
namespace {

using Sparse = SparseMatrix;
using Cholesky = Eigen::CholmodSupernodalLLT<Sparse, Eigen::Lower>;

/// y = (A - sigma B)^-1 x through a factor the caller owns (Spectra's op concept).
class FactorOp {
 public:
  using Scalar = double;
  FactorOp(Index n, std::function<void(const double*, double*)> solve) : m_n(n), m_solve(std::move(solve)) {}
  [[nodiscard]] Eigen::Index rows() const { return m_n; }
  [[nodiscard]] Eigen::Index cols() const { return m_n; }
  void set_shift(double) {}  // the factor already includes the shift
  void perform_op(const double* x, double* y) const { m_solve(x, y); }

 private:
  Index m_n;
  std::function<void(const double*, double*)> m_solve;
};

/// Lowest n eigenpairs of (A, B) near `sigma`, given (A - sigma B)^-1 as `op`.
std::pair<Vector, Matrix> lowest_pairs(FactorOp& op, const Sparse& b, Index n, double sigma, const char* what) {
  Spectra::SparseSymMatProd<double, Eigen::Lower, Eigen::ColMajor, int> bop(b);
  const Index size = op.rows();
  const Index ncv = std::min<Index>(size, std::max<Index>(2 * n + 1, 24));
  Spectra::SymGEigsShiftSolver<FactorOp, decltype(bop), Spectra::GEigsMode::ShiftInvert> eigs(op, bop, n, ncv, sigma);
  // Deterministic start vector: runs repeat bit for bit.
  Vector start = Vector::Ones(size);
  for (Index i = 0; i < size; ++i) start[i] += 0.5 * std::sin(0.37 * static_cast<double>(i));
  eigs.init(start.data());
  const Index converged = eigs.compute(Spectra::SortRule::LargestMagn, 2000, 1e-12, Spectra::SortRule::SmallestAlge);
  if (eigs.info() != Spectra::CompInfo::Successful) {
    throw numerical_error("{}: the shift-invert Lanczos solver converged {} of {} eigenpairs", what, converged, n);
  }
  return {eigs.eigenvalues(), eigs.eigenvectors()};
}

/// Rows of the six rigid-body motions (about the origin) in the independent DOFs u_hat.
Matrix rigid_motions_hat(const mesh::FeModel& model) {
  const auto& c = model.coupling;
  Matrix r = Matrix::Zero(c.n_independent(), 6);
  for (std::size_t k = 0; k < c.free_fe_dofs.size(); ++k) {
    const Index dof = c.free_fe_dofs[k];
    r.row(static_cast<Index>(k)) = mesh::rigid_map(model.mesh.nodes.col(dof / 3)).row(dof % 3);
  }
  for (std::size_t m = 0; m < model.interfaces.size(); ++m) {
    const auto& itf = model.interfaces[m];
    Eigen::Matrix<double, 6, 6> master = Eigen::Matrix<double, 6, 6>::Identity();
    master.topRows<3>() = mesh::rigid_map(itf.spec.master);
    Index row = c.master_offset[m];
    for (int d = 0; d < 6; ++d) {
      if (itf.spec.coupling == mesh::Coupling::rbe3 && !itf.spec.dofs[static_cast<std::size_t>(d)]) continue;
      r.row(row++) = master.row(d);
    }
  }
  return r;
}

std::string describe_motion(const Eigen::Matrix<double, 6, 1>& motion) {
  const Vector3 t = motion.head<3>();
  const Vector3 w = motion.tail<3>();
  if (w.norm() > 1e-6 * (t.norm() + w.norm())) {
    const Vector3 axis = w.normalized();
    // Point on the rotation axis closest to the origin: p = w x t / |w|^2.
    const Vector3 p = w.cross(t) / w.squaredNorm();
    return fmt::format("rotation about the axis ({:.3f}, {:.3f}, {:.3f}) through ({:.4g}, {:.4g}, {:.4g}) m", axis[0],
                       axis[1], axis[2], p[0], p[1], p[2]);
  }
  const Vector3 d = t.normalized();
  return fmt::format("translation along ({:.3f}, {:.3f}, {:.3f})", d[0], d[1], d[2]);
}

}  // namespace

Vector ModeSet::frequencies_hz() const {
  return omega2.cwiseMax(0.0).cwiseSqrt() / (2.0 * std::numbers::pi);
}

ModeSet craig_bampton(const mesh::FeModel& model, const ReduceOptions& options) {
  const auto& coupling = model.coupling;
  const Index n_hat = coupling.n_independent();
  const auto n_b = static_cast<Index>(coupling.boundary.size());
  if (n_b == 0) {
    throw input_error("{}: part '{}' has no boundary DOFs (define interfaces with dofs in its part file)",
                      model.mesh.source, model.part_name);
  }
  const Index n_i = n_hat - n_b;
  ModeSet out;
  out.n_boundary = n_b;
  out.boundary_labels = coupling.boundary_labels;

  // 1. K_hat = T^T K T, M_hat = T^T M T and the boundary / internal split.
  const Sparse tt = coupling.T.transpose();
  const Sparse k_hat = tt * model.matrices.stiffness * coupling.T;
  const Sparse m_hat = tt * model.matrices.mass * coupling.T;
  std::vector<Index> local(static_cast<std::size_t>(n_hat), -1);
  std::vector<bool> boundary(static_cast<std::size_t>(n_hat), false);
  for (Index k = 0; k < n_b; ++k) {
    boundary[static_cast<std::size_t>(coupling.boundary[static_cast<std::size_t>(k)])] = true;
    local[static_cast<std::size_t>(coupling.boundary[static_cast<std::size_t>(k)])] = k;
  }
  std::vector<Index> internal;
  internal.reserve(static_cast<std::size_t>(n_i));
  for (Index d = 0; d < n_hat; ++d) {
    if (!boundary[static_cast<std::size_t>(d)]) {
      local[static_cast<std::size_t>(d)] = static_cast<Index>(internal.size());
      internal.push_back(d);
    }
  }
  auto split = [&](const Sparse& a, Sparse& ii, Sparse& ib) {
    std::vector<Triplet> t_ii;
    std::vector<Triplet> t_ib;
    t_ii.reserve(static_cast<std::size_t>(a.nonZeros()));
    for (Index j = 0; j < a.outerSize(); ++j) {
      const bool jb = boundary[static_cast<std::size_t>(j)];
      const auto lj = static_cast<int>(local[static_cast<std::size_t>(j)]);
      for (Sparse::InnerIterator it(a, j); it; ++it) {
        if (boundary[static_cast<std::size_t>(it.row())]) continue;
        const auto li = static_cast<int>(local[static_cast<std::size_t>(it.row())]);
        if (jb) {
          t_ib.emplace_back(li, lj, it.value());
        } else if (li >= lj) {
          t_ii.emplace_back(li, lj, it.value());  // lower triangle is all CHOLMOD reads
        }
      }
    }
    ii.resize(n_i, n_i);
    ii.setFromTriplets(t_ii.begin(), t_ii.end());
    ib.resize(n_i, n_b);
    ib.setFromTriplets(t_ib.begin(), t_ib.end());
  };
  Sparse k_ii;
  Sparse k_ib;
  Sparse m_ii;
  Sparse m_ib;
  split(k_hat, k_ii, k_ib);
  split(m_hat, m_ii, m_ib);

  // 2. Does the boundary hold the part? A rigid motion with zero boundary DOFs makes K_ii singular.
  const Matrix r_hat = rigid_motions_hat(model);
  Matrix r_b(n_b, 6);
  for (Index k = 0; k < n_b; ++k) r_b.row(k) = r_hat.row(coupling.boundary[static_cast<std::size_t>(k)]);
  {
    Matrix scaled = r_b;
    const double length = std::max(1e-9, (model.mesh.nodes.rowwise().maxCoeff() - model.mesh.nodes.rowwise().minCoeff()).norm());
    scaled.rightCols<3>() /= length;  // rotations and translations on one scale
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(scaled.transpose() * scaled);
    if (eig.eigenvalues()[0] <= 1e-12 * eig.eigenvalues()[5]) {
      Eigen::Matrix<double, 6, 1> motion = eig.eigenvectors().col(0);
      motion.tail<3>() /= length;
      throw numerical_error(
          "{}: K_ii is singular: with the boundary DOFs of part '{}' held, the part is still free in a {}. Add "
          "boundary DOFs that stop this motion to an interface",
          model.mesh.source, model.part_name, describe_motion(motion));
    }
  }

  // 3. One sparse Cholesky of K_ii (CHOLMOD, fill-reducing ordering); constraint modes.
  io::Progress progress("reducing: factor K_ii", 0, options.progress);
  Cholesky factor;
  factor.compute(k_ii);
  if (factor.info() != Eigen::Success) {
    throw numerical_error("{}: K_ii ({} x {}) of part '{}' is not positive definite: a mechanism inside the part "
                          "(an element or node not held by the rest)",
                          model.mesh.source, n_i, n_i, model.part_name);
  }
  const Matrix t_ib = -factor.solve(Matrix(k_ib));
  progress.update(1);

  // 4. Fixed-interface normal modes, reusing the factor when the shift is zero.
  Vector fixed_omega2;
  Matrix fixed_phi;
  const double sigma = std::pow(2.0 * std::numbers::pi * options.shift_hz, 2);
  const bool want_modes = options.n_fixed_modes > 0 || options.max_frequency_hz > 0.0;
  if (want_modes) {
    if (options.n_fixed_modes >= n_i) {
      throw input_error("{}: {} fixed-interface modes asked for, but part '{}' has only {} internal DOFs",
                        model.mesh.source, options.n_fixed_modes, model.part_name, n_i);
    }
    Eigen::CholmodSimplicialLDLT<Sparse, Eigen::Lower> shifted;
    std::function<void(const double*, double*)> solve;
    if (sigma == 0.0) {
      solve = [&](const double* x, double* y) {
        Eigen::Map<Vector>(y, n_i) = factor.solve(Eigen::Map<const Vector>(x, n_i));
      };
    } else {
      shifted.compute(Sparse(k_ii - sigma * m_ii));
      if (shifted.info() != Eigen::Success) throw numerical_error("{}: K_ii - sigma M_ii could not be factored", model.mesh.source);
      solve = [&](const double* x, double* y) {
        Eigen::Map<Vector>(y, n_i) = shifted.solve(Eigen::Map<const Vector>(x, n_i));
      };
    }
    FactorOp op(n_i, solve);
    Index n = options.n_fixed_modes > 0 ? options.n_fixed_modes : 8;
    while (true) {
      n = std::min<Index>(n, n_i - 1);
      auto [values, vectors] = lowest_pairs(op, m_ii, n, sigma, "fixed-interface modes");
      fixed_omega2 = values;
      fixed_phi = vectors;
      if (options.n_fixed_modes > 0) break;
      const double w_max = std::pow(2.0 * std::numbers::pi * options.max_frequency_hz, 2);
      if (values[values.size() - 1] > w_max || n >= n_i - 1) {
        Index keep = 0;
        while (keep < values.size() && values[keep] <= w_max) ++keep;
        fixed_omega2 = values.head(keep);
        fixed_phi = vectors.leftCols(keep);
        break;
      }
      n *= 2;
    }
  }
  out.n_fixed = fixed_omega2.size();
  out.fixed_interface_hz = fixed_omega2.cwiseMax(0.0).cwiseSqrt() / (2.0 * std::numbers::pi);
  progress.update(2);

  // 5. Psi_CB in u_hat, reduced matrices.
  const Index n_cb = n_b + out.n_fixed;
  Matrix psi_hat = Matrix::Zero(n_hat, n_cb);
  for (Index k = 0; k < n_b; ++k) psi_hat(coupling.boundary[static_cast<std::size_t>(k)], k) = 1.0;
  for (Index k = 0; k < n_i; ++k) {
    psi_hat.row(internal[static_cast<std::size_t>(k)]).head(n_b) = t_ib.row(k);
    if (out.n_fixed > 0) psi_hat.row(internal[static_cast<std::size_t>(k)]).tail(out.n_fixed) = fixed_phi.row(k);
  }
  const Matrix k_psi = k_hat * psi_hat;
  const Matrix m_psi = m_hat * psi_hat;
  out.k_cb = psi_hat.transpose() * k_psi;
  out.m_cb = psi_hat.transpose() * m_psi;
  out.k_cb = 0.5 * (out.k_cb + out.k_cb.transpose()).eval();
  out.m_cb = 0.5 * (out.m_cb + out.m_cb.transpose()).eval();

  // 6. Orthogonalisation and removal of the rigid-body vectors.
  Eigen::GeneralizedSelfAdjointEigenSolver<Matrix> gevp(out.k_cb, out.m_cb);
  if (gevp.info() != Eigen::Success) throw numerical_error("{}: M_CB is not positive definite", model.mesh.source);
  const Vector lambda = gevp.eigenvalues();
  const Matrix xi_all = gevp.eigenvectors();  // M_CB-normalised
  Matrix r_cb = Matrix::Zero(n_cb, 6);
  r_cb.topRows(n_b) = r_b;
  const Matrix g = r_cb.transpose() * out.m_cb * r_cb;
  const Eigen::LDLT<Matrix> g_inv(g);
  const double lambda_scale = std::max(std::abs(lambda[lambda.size() - 1]), 1e-300);
  std::vector<Index> elastic;
  std::vector<Index> rigid;
  Vector projection(n_cb);
  for (Index k = 0; k < n_cb; ++k) {
    const Vector rhs = r_cb.transpose() * (out.m_cb * xi_all.col(k));
    projection[k] = rhs.dot(g_inv.solve(rhs));
    const bool is_rigid = projection[k] > 0.99 && lambda[k] < 1e-8 * lambda_scale;
    (is_rigid ? rigid : elastic).push_back(k);
  }
  if (rigid.size() != 6) {
    spdlog::warn("{}: {} rigid-body vectors identified in the reduced set (expected 6 for a free part)",
                 model.mesh.source, rigid.size());
  }
  out.xi.resize(n_cb, static_cast<Index>(elastic.size()));
  out.omega2.resize(static_cast<Index>(elastic.size()));
  for (std::size_t k = 0; k < elastic.size(); ++k) {
    out.xi.col(static_cast<Index>(k)) = xi_all.col(elastic[k]);
    out.omega2[static_cast<Index>(k)] = lambda[elastic[k]];
  }
  out.rigid_xi.resize(n_cb, static_cast<Index>(rigid.size()));
  out.rigid_omega2.resize(static_cast<Index>(rigid.size()));
  out.rigid_projection.resize(static_cast<Index>(rigid.size()));
  for (std::size_t k = 0; k < rigid.size(); ++k) {
    out.rigid_xi.col(static_cast<Index>(k)) = xi_all.col(rigid[k]);
    out.rigid_omega2[static_cast<Index>(k)] = lambda[rigid[k]];
    out.rigid_projection[static_cast<Index>(k)] = projection[rigid[k]];
  }

  // 7. The mode set at every FE DOF and at the masters.
  const Matrix psi_hat_modes = psi_hat * out.xi;
  out.psi = coupling.T * psi_hat_modes;
  out.psi_cb = coupling.T * psi_hat;
  out.psi_masters = Matrix::Zero(6 * static_cast<Index>(model.interfaces.size()), out.n_modes());
  for (std::size_t m = 0; m < model.interfaces.size(); ++m) {
    const auto& itf = model.interfaces[m];
    Index row = coupling.master_offset[m];
    if (itf.spec.coupling == mesh::Coupling::rbe2) {
      out.psi_masters.middleRows(6 * static_cast<Index>(m), 6) = psi_hat_modes.middleRows(row, 6);
      continue;
    }
    // RBE3: the weighted least-squares rigid fit of the patch gives all six master motions.
    const auto n_s = static_cast<Index>(itf.nodes.size());
    Matrix gm(3 * n_s, 6);
    Vector w(3 * n_s);
    Matrix us(3 * n_s, out.n_modes());
    for (Index s = 0; s < n_s; ++s) {
      const Index node = itf.nodes[static_cast<std::size_t>(s)];
      gm.middleRows<3>(3 * s) = mesh::rigid_map(model.mesh.nodes.col(node) - itf.spec.master);
      w.segment<3>(3 * s).setConstant(itf.weights[s]);
      us.middleRows(3 * s, 3) = out.psi.middleRows(3 * node, 3);
    }
    const Matrix gtw = gm.transpose() * w.asDiagonal();
    out.psi_masters.middleRows(6 * static_cast<Index>(m), 6) = (gtw * gm).ldlt().solve(gtw * us);
  }
  progress.update(3);

  // 8. Optional full FE free-free solution, for comparison tables.
  if (options.n_free_free > 0) {
    const double free_sigma = -std::pow(2.0 * std::numbers::pi, 2);
    Sparse k_lower = Sparse(model.matrices.stiffness - free_sigma * model.matrices.mass).triangularView<Eigen::Lower>();
    Cholesky free_factor;
    free_factor.compute(k_lower);
    if (free_factor.info() != Eigen::Success) throw numerical_error("{}: K + s M could not be factored", model.mesh.source);
    const Index n_fe = model.mesh.n_dofs();
    FactorOp op(n_fe, [&](const double* x, double* y) {
      Eigen::Map<Vector>(y, n_fe) = free_factor.solve(Eigen::Map<const Vector>(x, n_fe));
    });
    const Sparse m_lower = model.matrices.mass.triangularView<Eigen::Lower>();
    auto [values, vectors] = lowest_pairs(op, m_lower, options.n_free_free + 6, free_sigma, "full free-free modes");
    out.free_free_hz = values.tail(options.n_free_free).cwiseMax(0.0).cwiseSqrt() / (2.0 * std::numbers::pi);
  }
  progress.finish();
  return out;
}

}  // namespace shimmy::reduce
