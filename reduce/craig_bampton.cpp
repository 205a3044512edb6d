#include "reduce/craig_bampton.h"

#include "io/check.h"
#include "io/dense.h"
#include "io/error.h"
#include "io/memory.h"
#include "io/progress.h"
#include "mesh/mass_properties.h"
#include "reduce/block_lanczos.h"
#include "reduce/sparse_cholesky.h"
#include "reduce/spectra_lanczos.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <Eigen/Dense>

#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>

namespace shimmy::reduce {
namespace {

using Sparse = SparseMatrix;

/// Below this fraction of the part's eigenvalue scale, an eigenvalue is zero (rigid motion).
constexpr double k_rigid_eigenvalue = 1e-8;

/// The part's eigenvalue scale, max_i K_ii(i,i) / M_ii(i,i) [1/s^2]: about the highest
/// element frequency squared, and independent of the units the part is given in.
double eigenvalue_scale(const Vector& k_diagonal, const Sparse& m) {
  const Vector m_diagonal = m.diagonal();
  double scale = 0.0;
  for (Index i = 0; i < k_diagonal.size(); ++i) {
    if (m_diagonal[i] > 0.0) scale = std::max(scale, k_diagonal[i] / m_diagonal[i]);
  }
  return std::max(scale, std::numeric_limits<double>::min());
}

/// Rows of the six rigid-body motions (rotations about `about`) in the independent DOFs u_hat.
Matrix rigid_motions_hat(const mesh::FeModel& model, const Vector3& about) {
  const auto& c = model.coupling;
  Matrix r = Matrix::Zero(c.n_independent(), 6);
  for (std::size_t k = 0; k < c.free_fe_dofs.size(); ++k) {
    const Index dof = c.free_fe_dofs[k];
    r.row(static_cast<Index>(k)) = mesh::rigid_map(Vector3(model.mesh.nodes.col(dof / 3)) - about).row(dof % 3);
  }
  for (std::size_t m = 0; m < model.interfaces.size(); ++m) {
    const auto& itf = model.interfaces[m];
    Eigen::Matrix<double, 6, 6> master = Eigen::Matrix<double, 6, 6>::Identity();
    master.topRows<3>() = mesh::rigid_map(itf.spec.master - about);
    Index row = c.master_offset[m];
    for (int d = 0; d < 6; ++d) {
      if (itf.spec.coupling == mesh::Coupling::rbe3 && !itf.spec.dofs[static_cast<std::size_t>(d)]) continue;
      r.row(row++) = master.row(d);
    }
  }
  return r;
}

std::string describe_motion(const Eigen::Matrix<double, 6, 1>& motion, const Vector3& about) {
  const Vector3 t = motion.head<3>();
  const Vector3 w = motion.tail<3>();
  if (w.norm() > 1e-6 * (t.norm() + w.norm())) {
    const Vector3 axis = w.normalized();
    // Point on the rotation axis closest to the reference point: about + w x t / |w|^2.
    const Vector3 p = about + w.cross(t) / w.squaredNorm();
    return fmt::format("rotation about the axis ({:.3f}, {:.3f}, {:.3f}) through ({:.4g}, {:.4g}, {:.4g}) m", axis[0],
                       axis[1], axis[2], p[0], p[1], p[2]);
  }
  const Vector3 d = t.normalized();
  return fmt::format("translation along ({:.3f}, {:.3f}, {:.3f})", d[0], d[1], d[2]);
}

}  // namespace

Vector ModeSet::frequencies_hz() const { return omega2.cwiseMax(0.0).cwiseSqrt() / (2.0 * std::numbers::pi); }

ModeSet craig_bampton(const mesh::FeModel& model, const ReduceOptions& options) {
  return craig_bampton(model, partition(model), options);
}

ModeSet craig_bampton(const mesh::FeModel& model, PartitionedMatrices&& blocks, const ReduceOptions& options,
                      const std::function<PartitionedMatrices()>& mass_blocks) {
  const auto& coupling = model.coupling;
  const Index n_hat = coupling.n_independent();
  const auto n_b = static_cast<Index>(coupling.boundary.size());
  if (n_b == 0) {
    throw input_error("{}: part '{}' has no boundary DOFs (define interfaces with dofs in its part file)",
                      model.mesh.source, model.part_name);
  }
  const Index n_i = n_hat - n_b;
  if (n_i == 0)
    throw input_error(
        "{}: part '{}' has no internal DOFs: its interfaces tie every node (select fewer nodes, or surface_only = "
        "true)",
        model.mesh.source, model.part_name);
  io::StepLog steps("reduce");
  ModeSet out;
  out.n_boundary = n_b;
  out.boundary_labels = coupling.boundary_labels;

  const std::vector<Index>& internal = blocks.internal;
  const Sparse& k_ib = blocks.k_ib;
  const Matrix& k_bb = blocks.k_bb;
  const Sparse& m_ii = blocks.m_ii;
  const Sparse& m_ib = blocks.m_ib;
  const Matrix& m_bb = blocks.m_bb;
  if (static_cast<Index>(internal.size()) != n_i || blocks.k_ii.rows() != n_i || k_bb.rows() != n_b) {
    SHIMMY_FAIL("reduce::craig_bampton: the blocks do not belong to this model");
  }
  // The M blocks, when they came later (m_ii, m_ib and m_bb are references into `blocks`).
  auto load_mass = [&] {
    if (blocks.m_bb.rows() == n_b) return;
    SHIMMY_CHECK(mass_blocks, "reduce::craig_bampton: no M blocks and no way to get them");
    io::release_free_memory();  // the solves' work space, before M is read
    PartitionedMatrices m = mass_blocks();
    if (m.m_ii.rows() != n_i || m.m_bb.rows() != n_b) {
      SHIMMY_FAIL("reduce::craig_bampton: the M blocks do not belong to this model");
    }
    blocks.m_ii.swap(m.m_ii);
    blocks.m_ib.swap(m.m_ib);
    blocks.m_bb = std::move(m.m_bb);
    m = PartitionedMatrices{};
    io::release_free_memory();  // and M, read for its blocks
    steps.lap("M_ii, M_ib, M_bb");
  };
  const Index n_fe = model.mesh.n_dofs();
  // The counts asked for, against what the eigensolvers can deliver, before any work.
  {
    const BlockLanczosOptions solver;
    const Index fixed_max = block_lanczos_capacity(n_i, solver);
    if (options.eigensolver == Eigensolver::block_lanczos && options.n_fixed_modes < n_i &&
        options.n_fixed_modes > fixed_max)
      throw input_error(
          "{}: {} fixed-interface modes asked for; the block Lanczos delivers at most {} of part '{}' "
          "({} internal DOFs)",
          model.mesh.source, options.n_fixed_modes, fixed_max, model.part_name, n_i);
    const Index free_max = std::min(n_fe - 1, block_lanczos_capacity(n_fe, solver)) - 6;
    if (options.n_free_free > free_max)
      throw input_error("{}: {} full free-free modes asked for; at most {} of part '{}' ({} DOFs, 6 rigid-body modes)",
                        model.mesh.source, options.n_free_free, std::max<Index>(free_max, 0), model.part_name, n_fe);
  }
  // 2. Does the boundary hold the part? A rigid motion with zero boundary DOFs makes K_ii singular.
  // About the part's centre: about the origin, a part 1 km away had its rotations nearly
  // translations there, and a clamped part was called free in a rotation.
  const Vector3 centre = 0.5 * (model.mesh.nodes.rowwise().maxCoeff() + model.mesh.nodes.rowwise().minCoeff());
  const Matrix r_hat = rigid_motions_hat(model, centre);
  Matrix r_b(n_b, 6);
  for (Index k = 0; k < n_b; ++k) r_b.row(k) = r_hat.row(coupling.boundary[static_cast<std::size_t>(k)]);
  {
    Matrix scaled = r_b;
    const double length =
        std::max(1e-9, (model.mesh.nodes.rowwise().maxCoeff() - model.mesh.nodes.rowwise().minCoeff()).norm());
    scaled.rightCols<3>() /= length;  // rotations and translations on one scale
    const auto eig = dense::symmetric_eigen(scaled.transpose() * scaled);
    if (!eig)
      throw numerical_error("{}: the 6 x 6 rigid-motion eigenproblem of part '{}' failed", model.mesh.source,
                            model.part_name);
    if (eig->values[0] <= 1e-12 * eig->values[5]) {
      Eigen::Matrix<double, 6, 1> motion = eig->vectors.col(0);
      motion.tail<3>() /= length;
      throw numerical_error(
          "{}: K_ii is singular: with the boundary DOFs of part '{}' held, the part is still free in a {}. Add "
          "boundary DOFs that stop this motion to an interface",
          model.mesh.source, model.part_name, describe_motion(motion, centre));
    }
  }

  // 3. One sparse Cholesky of K_ii (CHOLMOD supernodal, nested dissection of the node
  //    graph), which takes K_ii over; constraint modes in one block solve (below).
  const double sigma = std::pow(2.0 * std::numbers::pi * options.shift_hz, 2);
  const bool want_modes = options.n_fixed_modes > 0 || options.max_frequency_hz > 0.0;
  if (want_modes && options.n_fixed_modes >= n_i) {
    throw input_error(
        "{}: {} fixed-interface modes asked for; part '{}' has {} internal DOFs, so at most {} (the eigensolvers "
        "need one DOF more than the modes they find)",
        model.mesh.source, options.n_fixed_modes, model.part_name, n_i, n_i - 1);
  }
  Sparse shifted_matrix;
  Sparse k_ii_for_counts;  // with a shift: K_ii again, to count the frequencies in a band
  if (want_modes && sigma != 0.0) {
    load_mass();
    shifted_matrix = blocks.k_ii - sigma * m_ii;
    k_ii_for_counts = blocks.k_ii;
  }
  io::Progress progress("reducing: factor K_ii", 0, options.progress);
  const std::vector<Index> group = node_groups(model, internal);
  auto name_column = [&](Index column) {
    if (column < 0) return std::string("a master DOF");
    const Index d = internal[static_cast<std::size_t>(column)];
    if (d >= static_cast<Index>(coupling.free_fe_dofs.size())) return std::string("a master DOF");
    const Index dof = coupling.free_fe_dofs[static_cast<std::size_t>(d)];
    return fmt::format("node {} (u{})", model.mesh.node_label(dof / 3), "xyz"[dof % 3]);
  };
  // The part's own eigenvalue scale (max_i K_ii / M_ii, about the highest element
  // frequency squared): what "zero" means for a rigid-body eigenvalue, whatever the units
  // or the size of the part. Its diagonal now, before the factor takes K_ii over.
  const Vector k_ii_diagonal = blocks.k_ii.diagonal();
  std::optional<SparseCholesky> factor;
  try {
    factor.emplace(std::move(blocks.k_ii), group);
  } catch (const NotPositiveDefinite& e) {
    throw numerical_error(
        "{}: K_ii ({} x {}) of part '{}' is not positive definite, first at {}: a mechanism inside the "
        "part (an element or node not held by the rest)",
        model.mesh.source, n_i, n_i, model.part_name, name_column(e.column));
  }
  steps.lap("CHOLMOD factor of K_ii");
  spdlog::debug("  reduce: factor of K_ii: {:.3g} nonzeros, {:.0f} MB, {:.3g} flop", factor->factor_nonzeros(),
                factor->factor_megabytes(), factor->factor_flops());
  // Constraint modes from the factor of K_ii: after the fixed-interface modes when those
  // reuse it (T_ib is then not in memory beside the Lanczos basis, the peak), before them
  // when a shift replaces it.
  Matrix t_ib;
  auto constraint_modes = [&] {
    io::release_free_memory();  // the Lanczos basis' pages, which the solve cannot all reuse
    t_ib = -factor->solve(Matrix(k_ib));
    steps.lap("constraint modes");
  };
  const bool shifted = want_modes && sigma != 0.0;
  if (shifted) constraint_modes();
  load_mass();

  // 4. Fixed-interface normal modes: block shift-invert Lanczos, reusing the factor when
  //    the shift is zero.
  Vector fixed_omega2;
  Matrix fixed_phi;
  if (want_modes) {
    if (sigma != 0.0) {
      factor.reset();
      try {
        factor.emplace(std::move(shifted_matrix), group, Factorization::ldlt);  // may be indefinite: L D L^T
        // Shift-invert finds the modes nearest the shift: above the lowest fixed-interface
        // frequency, those are not the lowest, and --max-frequency's were lost (0 modes at
        // --shift 30 kHz, 0.6 MHz modes at 1e12 Hz, each with exit 0). The inertia of
        // K_ii - sigma M_ii counts the frequencies below the shift.
        if (const Index below = factor->negative_pivots(); below > 0 && options.max_frequency_hz > 0.0)
          throw input_error(
              "{}: --shift {:g} Hz lies above {} fixed-interface frequenc{} of part '{}': the shift-invert solver "
              "finds the modes nearest its shift, and --max-frequency {:g} Hz wants every one below it; expected a "
              "shift below the lowest fixed-interface frequency (the default 0 is), or --modes",
              model.mesh.source, options.shift_hz, below, below == 1 ? "y" : "ies", model.part_name,
              options.max_frequency_hz);
      } catch (const NotPositiveDefinite& e) {
        throw Singular(fmt::format("{}: K_ii - sigma M_ii is singular at the shift {} Hz (a fixed-interface "
                                   "frequency); move --shift a little",
                                   model.mesh.source, options.shift_hz),
                       "K_ii - sigma M_ii", static_cast<long>(e.column));
      }
    }
    const SparseCholesky& op = *factor;
    auto apply_m = [&](const Matrix& x) { return Matrix(m_ii.selfadjointView<Eigen::Lower>() * x); };
    if (options.eigensolver == Eigensolver::block_lanczos) {
      BlockLanczosOptions lanczos;
      lanczos.sigma = sigma;
      if (options.max_frequency_hz > 0.0)
        lanczos.max_eigenvalue = std::pow(2.0 * std::numbers::pi * options.max_frequency_hz, 2);
      BlockLanczosResult eig;
      try {
        if (sigma == 0.0) {
          // K_ii = P^T L L^T P: the symmetric operator L^-1 P M P^T L^-T in the Euclidean inner
          // product stores no M-products of the basis (168 MiB on the 290k-DOF block); its
          // eigenvectors y give phi = P^T L^-T y, M-normalised here.
          eig = block_lanczos(
              n_i, [&](const Matrix& y) { return op.solve_lower(apply_m(op.solve_upper(y))); }, {},
              options.n_fixed_modes, lanczos);
          eig.vectors = op.solve_upper(eig.vectors);
          const Matrix m_phi = apply_m(eig.vectors);
          for (Index k = 0; k < eig.vectors.cols(); ++k)
            eig.vectors.col(k) /= std::sqrt(eig.vectors.col(k).dot(m_phi.col(k)));
        } else {
          eig = block_lanczos(
              n_i, [&](const Matrix& x) { return op.solve(x); }, apply_m, options.n_fixed_modes, lanczos);
        }
      } catch (const NumericalError& e) {
        if (options.max_frequency_hz <= 0.0) throw;
        throw numerical_error(
            "{}: part '{}' has more fixed-interface modes below --max-frequency {:g} Hz than the block Lanczos holds "
            "({}); lower the frequency, or give --modes",
            model.mesh.source, model.part_name, options.max_frequency_hz, e.what());
      }
      fixed_omega2 = eig.values;
      fixed_phi = std::move(eig.vectors);
      spdlog::debug("  reduce: block Lanczos: {} block solves of {} vectors, basis {}", eig.block_solves,
                    lanczos.block_size, eig.basis_size);
    } else {
      // Spectra's single-vector shift-invert Lanczos on the same factor (the cross-check).
      const auto spectra_op = [&](const double* x, double* y) {
        Eigen::Map<Vector>(y, n_i) = op.solve(Eigen::Map<const Vector>(x, n_i));
      };
      Index n = options.n_fixed_modes > 0 ? options.n_fixed_modes : 8;
      while (true) {
        n = std::min<Index>(n, n_i - 1);
        auto [values, vectors] = spectra_lowest_pairs(n_i, spectra_op, m_ii, n, sigma, "fixed-interface modes");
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
  }
  if (want_modes) steps.lap("fixed-interface modes");
  // With a shift, the modes found must be every mode of the part between the lowest and
  // the highest of them (Sylvester's inertia of K_ii - s M_ii at both ends counts them): a
  // shift far from the spectrum had the solver return 0.6 MHz modes for --shift 1e12 Hz,
  // neither the lowest nor the nearest, with exit 0.
  if (want_modes && sigma != 0.0 && fixed_omega2.size() > 0) {
    auto below = [&](double omega2) {
      const Sparse moved = k_ii_for_counts - omega2 * m_ii;
      try {
        return SparseCholesky(moved, group, Factorization::ldlt).negative_pivots();
      } catch (const NotPositiveDefinite&) {
        return SparseCholesky(Sparse(k_ii_for_counts - omega2 * (1.0 + 1e-9) * m_ii), group, Factorization::ldlt)
            .negative_pivots();
      }
    };
    const double lo = fixed_omega2.minCoeff(), hi = fixed_omega2.maxCoeff();
    const Index in_band = below(hi * (1.0 + 1e-8) + 1e-300) - below(lo * (1.0 - 1e-8));
    if (in_band != fixed_omega2.size())
      throw numerical_error(
          "{}: --shift {:g} Hz: the {} fixed-interface modes found from {:.6g} to {:.6g} Hz are not the part's modes "
          "in that band ({} are): the shift is too far from the modes wanted; expected --shift near them, or 0 for "
          "the lowest",
          model.mesh.source, options.shift_hz, fixed_omega2.size(),
          std::sqrt(std::max(lo, 0.0)) / (2 * std::numbers::pi), std::sqrt(std::max(hi, 0.0)) / (2 * std::numbers::pi),
          in_band);
    k_ii_for_counts = Sparse();
  }
  if (options.max_frequency_hz > 0.0 && fixed_omega2.size() == 0)
    spdlog::warn(
        "{}: no fixed-interface mode of part '{}' below --max-frequency {:g} Hz: the set has the constraint "
        "modes only (n_k = 0)",
        model.mesh.source, model.part_name, options.max_frequency_hz);
  progress.update(1);
  if (!shifted) constraint_modes();
  factor.reset();  // the factor is the largest allocation: gone before the dense mode sets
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
  // K_CB = E^T K_bb E + E^T K_bi X + X^T K_ib E + X^T K_ii X with X = [T_ib, Phi] the
  // internal rows of Psi_CB and E = [I, 0] its boundary rows; M_CB likewise.
  const Matrix psi_fe = coupling.T * psi_hat;
  Matrix x_int(n_i, n_cb);
  x_int.leftCols(n_b) = t_ib;
  if (out.n_fixed > 0) x_int.rightCols(out.n_fixed) = fixed_phi;
  auto reduced = [&](const Sparse& ii, const Sparse& ib, const Matrix& bb) {
    Matrix r = x_int.transpose() * (ii.selfadjointView<Eigen::Lower>() * x_int);
    const Matrix bx = Matrix(ib.transpose() * x_int);  // n_b x n_cb
    r.topRows(n_b) += bx;
    r.leftCols(n_b) += bx.transpose();
    r.topLeftCorner(n_b, n_b) += bb;
    return Matrix(0.5 * (r + r.transpose()));
  };
  // K_CB needs no K_ii (the factor has taken it over): with K_ii T_ib = -K_ib and
  // K_ii Phi = M_ii Phi diag(w^2), its constraint block is the Schur complement
  // K_bb + K_ib^T T_ib, its modal block diag(w^2), and the coupling between them
  // (K_ib + K_ii T_ib)^T Phi vanishes. These hold to the solves' round-off and to the
  // square of the Ritz residuals (below 1e-8): the explicit product adds nothing.
  out.k_cb = Matrix::Zero(n_cb, n_cb);
  {
    const Matrix schur = k_bb + Matrix(k_ib.transpose() * t_ib);
    out.k_cb.topLeftCorner(n_b, n_b) = 0.5 * (schur + schur.transpose());
    for (Index k = 0; k < out.n_fixed; ++k) out.k_cb(n_b + k, n_b + k) = fixed_omega2[k];
  }
  out.m_cb = reduced(m_ii, m_ib, m_bb);

  steps.lap("Psi_CB, K_CB, M_CB");
  // 6. Orthogonalisation and removal of the rigid-body vectors.
  auto gevp = dense::generalized_symmetric_eigen(out.k_cb, out.m_cb);
  if (!gevp) throw numerical_error("{}: M_CB is not positive definite", model.mesh.source);
  const Vector lambda = std::move(gevp->values);
  const Matrix xi_all = std::move(gevp->vectors);  // M_CB-normalised
  Matrix r_cb = Matrix::Zero(n_cb, 6);
  r_cb.topRows(n_b) = r_b;
  const Matrix g = r_cb.transpose() * out.m_cb * r_cb;
  const Eigen::LDLT<Matrix> g_inv(g);
  // Rigid: (nearly) all of the vector in the span of the rigid motions, and an eigenvalue
  // that is round-off against the part's own scale. Not against the set's largest
  // eigenvalue: a set of rigid vectors only (one full interface, no fixed-interface modes)
  // has no elastic scale of its own, and its round-off would pass for an elastic mode.
  const double zero = k_rigid_eigenvalue * eigenvalue_scale(k_ii_diagonal, m_ii);
  std::vector<Index> elastic;
  std::vector<Index> rigid;
  Vector projection(n_cb);
  for (Index k = 0; k < n_cb; ++k) {
    const Vector rhs = r_cb.transpose() * (out.m_cb * xi_all.col(k));
    projection[k] = rhs.dot(g_inv.solve(rhs));
    const bool is_rigid = projection[k] > 0.99 && std::abs(lambda[k]) < zero;
    (is_rigid ? rigid : elastic).push_back(k);
  }
  // The boundary holds the part (step 2), so its constraint modes span the six rigid
  // motions: any other count is a failed reduction, not a remark.
  if (rigid.size() != 6) {
    std::string found;
    for (Index k = 0; k < std::min<Index>(n_cb, 8); ++k) {
      found += fmt::format("{}w^2 = {:.3g} 1/s^2 (rigid share {:.3f})", k == 0 ? "" : ", ", lambda[k], projection[k]);
    }
    throw numerical_error(
        "{}: {} rigid-body vectors identified in the reduced set of part '{}', expected the 6 its constraint modes "
        "span (zero here means |w^2| < {:.3g} 1/s^2, 1e-8 of the part's element scale); lowest: {}",
        model.mesh.source, rigid.size(), model.part_name, zero, found);
  }
  out.xi.resize(n_cb, static_cast<Index>(elastic.size()));
  out.omega2.resize(static_cast<Index>(elastic.size()));
  // A mode's sign is arbitrary and LAPACK's choice is not: each elastic mode is signed so
  // that its largest entry in the reduced basis is positive (the first of equal ones), and
  // the same part gives the same modal coordinates on every machine.
  const auto signed_mode = [&](Index k) -> Vector {
    const auto col = xi_all.col(k);
    Index at = 0;
    col.cwiseAbs().maxCoeff(&at);
    return col[at] < 0.0 ? Vector(-col) : Vector(col);
  };
  for (std::size_t k = 0; k < elastic.size(); ++k) {
    out.xi.col(static_cast<Index>(k)) = signed_mode(elastic[k]);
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

  steps.lap("orthogonalisation");
  out.damping_ratio = Vector::Constant(out.n_modes(), options.modal_damping);

  // 7. The mode set at every FE DOF and at the masters.
  const Matrix psi_hat_modes = psi_hat * out.xi;
  out.psi = coupling.T * psi_hat_modes;
  out.psi_cb = psi_fe;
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
    Matrix us(3 * n_s, out.n_modes());
    for (Index s = 0; s < n_s; ++s)
      us.middleRows(3 * s, 3) = out.psi.middleRows(3 * itf.nodes[static_cast<std::size_t>(s)], 3);
    out.psi_masters.middleRows(6 * static_cast<Index>(m), 6) = mesh::rbe3_fit(model.mesh, itf) * us;
  }
  progress.update(3);

  steps.lap("mode set at the FE DOFs and masters");
  // 8. Optional full FE free-free solution, for comparison tables.
  if (options.n_free_free > 0) {
    if (model.matrices.stiffness.rows() != n_fe || model.matrices.mass.rows() != n_fe) {
      SHIMMY_FAIL("reduce::craig_bampton: the full free-free solve needs the model's K and M");
    }
    // The shift on the part's own scale (a fixed -(2 pi 1 Hz)^2 against eigenvalues of
    // 1e10 left K + s M singular to round-off, and ghost values came through): a quarter of
    // the first elastic eigenvalue of the reduced set, which bounds the full one from
    // above, or without one 1e-6 of the element scale.
    const double scale = eigenvalue_scale(k_ii_diagonal, m_ii);
    const double free_sigma = -0.25 * (out.omega2.size() > 0 ? out.omega2[0] : 1e-6 * scale);
    std::vector<Index> node_of(static_cast<std::size_t>(n_fe));
    for (Index d = 0; d < n_fe; ++d) node_of[static_cast<std::size_t>(d)] = d / 3;
    const Sparse m_lower = model.matrices.mass.triangularView<Eigen::Lower>();
    std::optional<SparseCholesky> free_factor;
    try {
      free_factor.emplace(
          Sparse(Sparse(model.matrices.stiffness - free_sigma * model.matrices.mass).triangularView<Eigen::Lower>()),
          node_of);
    } catch (const NotPositiveDefinite&) {
      throw numerical_error("{}: K + s M could not be factored", model.mesh.source);
    }
    BlockLanczosOptions lanczos;
    lanczos.sigma = free_sigma;
    lanczos.block_size = 8;
    const BlockLanczosResult eig = block_lanczos(
        n_fe, [&](const Matrix& x) { return free_factor->solve(x); },
        [&](const Matrix& x) { return Matrix(m_lower.selfadjointView<Eigen::Lower>() * x); }, options.n_free_free + 6,
        lanczos);
    // Exactly six rigid values, at round-off, far below the first elastic one (the seventh):
    // a fraction of the element scale (1e-8 of max K_ii / M_ii) had called elastic modes up
    // to 2-3 kHz rigid on finely meshed parts (16 "rigid" values of the nose gear's piston,
    // whose first free-free mode is at 504 Hz, against round-off of 1e-5 1/s^2).
    const bool enough = eig.values.size() >= options.n_free_free + 6;
    const double free_zero = enough ? 1e-6 * std::abs(eig.values[6]) : 0.0;
    const auto n_zero = (eig.values.array().abs() < free_zero).count();
    if (n_zero != 6 || !enough) {
      throw numerical_error(
          "{}: the full free-free solve of part '{}' found {} rigid-body eigenvalues (|w^2| < {:.3g} "
          "1/s^2), expected 6; lowest w^2 = {:.4g}",
          model.mesh.source, model.part_name, n_zero, free_zero,
          fmt::join(eig.values.head(std::min<Index>(eig.values.size(), 8)), ", "));
    }
    out.free_free_hz = eig.values.tail(options.n_free_free).cwiseMax(0.0).cwiseSqrt() / (2.0 * std::numbers::pi);
  }
  if (options.n_free_free > 0) steps.lap("full free-free");
  progress.finish();
  return out;
}

}  // namespace shimmy::reduce
