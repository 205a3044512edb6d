#include "mesh/interface.h"

#include "io/dense.h"
#include "io/error.h"

#include <fmt/format.h>
#include <Eigen/Dense>

#include <algorithm>
#include <cctype>
#include <limits>
#include <map>

namespace shimmy::mesh {
namespace {

const char* selection_name(SelectionKind kind) {
  switch (kind) {
    case SelectionKind::sphere:
      return "sphere";
    case SelectionKind::cylinder:
      return "cylinder";
    case SelectionKind::box:
      return "box";
    case SelectionKind::node_set:
      return "node_set";
  }
  return "?";
}

/// G = stacked rigid maps of the nodes, with rotation columns scaled by the patch size so
/// that singular values compare translations and rotations on one scale.
Eigen::MatrixXd scaled_rigid_matrix(const VolumeMesh& mesh, const Interface& itf, double& length) {
  const auto n = static_cast<Index>(itf.nodes.size());
  double sum = 0.0;
  for (Index node : itf.nodes) sum += (mesh.nodes.col(node) - itf.spec.master).squaredNorm();
  length = std::sqrt(sum / static_cast<double>(n));
  if (length <= 0.0) length = 1.0;
  Eigen::MatrixXd g(3 * n, 6);
  for (Index k = 0; k < n; ++k) {
    g.middleRows<3>(3 * k) = rigid_map(mesh.nodes.col(itf.nodes[static_cast<std::size_t>(k)]) - itf.spec.master);
  }
  g.rightCols<3>() /= length;
  return g;
}

/// A master within the part's reach: no farther from its patch than the part's own size
/// (its bounding box's diagonal). A master 1 km off a 0.1 m part (a length in the wrong
/// unit) passed the patch's rank test and made K_ii numerically singular in the reduction,
/// whose message then named a rotation, not the master.
void check_master_near(const VolumeMesh& mesh, const Interface& itf) {
  if (itf.nodes.empty() || mesh.n_nodes() == 0) return;
  const double size = (mesh.nodes.rowwise().maxCoeff() - mesh.nodes.rowwise().minCoeff()).norm();
  double nearest = std::numeric_limits<double>::infinity();
  for (Index node : itf.nodes) nearest = std::min(nearest, (mesh.nodes.col(node) - itf.spec.master).norm());
  if (nearest > size)
    throw input_error(
        "{}: interface '{}': the master ({:.4g}, {:.4g}, {:.4g}) m is {:.4g} m from the nearest of its {} node(s), "
        "farther than the part's size ({:.4g} m): expected a master at its patch (check the position and the "
        "geometry's unit)",
        itf.spec.where, itf.spec.name, itf.spec.master[0], itf.spec.master[1], itf.spec.master[2], nearest,
        itf.nodes.size(), size);
}

void check_carries_motion(const VolumeMesh& mesh, const Interface& itf) {
  double length = 1.0;
  const Eigen::MatrixXd g = scaled_rigid_matrix(mesh, itf, length);
  // Eigen-decomposition of G^T G (6 x 6): also valid for fewer than two nodes.
  const auto eig = dense::symmetric_eigen(g.transpose() * g);
  if (!eig)
    throw numerical_error("{}: interface '{}': the 6 x 6 rigid-motion eigenproblem failed", itf.spec.where,
                          itf.spec.name);
  const auto& lambda = eig->values;  // ascending
  if (lambda[0] > 1e-16 * lambda[5]) return;
  // The eigenvector of the smallest eigenvalue is the motion the patch does not determine.
  const Eigen::Matrix<double, 6, 1> motion = eig->vectors.col(0);
  std::string what;
  if (motion.tail<3>().norm() > 0.5) {
    const Vector3 axis = motion.tail<3>().normalized();
    what = fmt::format("rotation about the axis ({:.3f}, {:.3f}, {:.3f})", axis[0], axis[1], axis[2]);
  } else {
    what = "a translation";
  }
  throw input_error(
      "{}: interface '{}': its {} selected node(s) cannot carry the master's {} ({} coupling needs at least three "
      "non-collinear nodes); widen the selection",
      itf.spec.where, itf.spec.name, itf.nodes.size(), what, itf.spec.coupling == Coupling::rbe2 ? "RBE2" : "RBE3");
}

}  // namespace

int InterfaceSpec::n_dofs() const { return static_cast<int>(std::count(dofs.begin(), dofs.end(), true)); }

Eigen::Matrix<double, 3, 6> rigid_map(const Vector3& r) {
  Eigen::Matrix<double, 3, 6> g;
  g.leftCols<3>().setIdentity();
  // -[r]x theta = theta x r
  g.rightCols<3>() << 0.0, r[2], -r[1], -r[2], 0.0, r[0], r[1], -r[0], 0.0;
  return g;
}

namespace {
/// The mesh's node set of this name; as in the decks, case does not matter (an exact match
/// first, then the one set whose name differs only in case).
const std::vector<Index>* find_node_set(const VolumeMesh& mesh, const std::string& name) {
  if (const auto it = mesh.node_sets.find(name); it != mesh.node_sets.end()) return &it->second;
  auto folded = [](std::string s) {
    for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return s;
  };
  const std::vector<Index>* found = nullptr;
  for (const auto& [n, set] : mesh.node_sets)
    if (folded(n) == folded(name)) {
      if (found) return nullptr;  // ambiguous: two sets differ only in case
      found = &set;
    }
  return found;
}
}  // namespace

std::vector<Index> select_nodes(const VolumeMesh& mesh, const std::vector<bool>& boundary, const Selection& sel) {
  std::vector<Index> out;
  if (sel.kind == SelectionKind::node_set) {
    const auto* set = find_node_set(mesh, sel.node_set);
    return set ? *set : out;
  }
  const Vector3 axis = sel.axis.normalized();
  for (Index i = 0; i < mesh.n_nodes(); ++i) {
    if (sel.surface_only && !boundary[static_cast<std::size_t>(i)]) continue;
    const Vector3 x = mesh.nodes.col(i);
    bool hit = false;
    switch (sel.kind) {
      case SelectionKind::sphere:
        hit = (x - sel.center).norm() <= sel.radius;
        break;
      case SelectionKind::cylinder: {
        const Vector3 d = x - sel.center;
        const double along = d.dot(axis);
        const double radial = (d - along * axis).norm();
        hit = std::abs(radial - sel.radius) <= sel.tolerance && along >= sel.axial_min && along <= sel.axial_max;
        break;
      }
      case SelectionKind::box:
        hit = (x.array() >= sel.box_min.array()).all() && (x.array() <= sel.box_max.array()).all();
        break;
      case SelectionKind::node_set:
        break;
    }
    if (hit) out.push_back(i);
  }
  return out;
}

std::vector<Interface> build_interfaces(const VolumeMesh& mesh, const std::vector<InterfaceSpec>& specs) {
  const std::vector<bool> boundary = boundary_nodes(mesh);
  std::vector<Interface> out;
  std::map<Index, std::size_t> owner;
  for (const auto& spec : specs) {
    Interface itf;
    itf.spec = spec;
    if (spec.n_dofs() == 0) {
      throw input_error("{}: interface '{}' has no boundary DOFs (expected a subset of ux, uy, uz, rx, ry, rz)",
                        spec.where, spec.name);
    }
    if (spec.selection.kind == SelectionKind::node_set && find_node_set(mesh, spec.selection.node_set) == nullptr) {
      std::vector<std::string> names;
      for (const auto& [name, set] : mesh.node_sets) names.push_back(name);
      throw input_error("{}: interface '{}': node set '{}' is not in {} (its node sets: {})", spec.where, spec.name,
                        spec.selection.node_set, mesh.source,
                        names.empty() ? "none" : fmt::format("{}", fmt::join(names, ", ")));
    }
    itf.nodes = select_nodes(mesh, boundary, spec.selection);
    if (itf.nodes.empty()) {
      throw input_error(
          "{}: interface '{}': the {} selection matches no {}node of the mesh ({} nodes, bounding box "
          "({:.4g}, {:.4g}, {:.4g}) .. ({:.4g}, {:.4g}, {:.4g}) m)",
          spec.where, spec.name, selection_name(spec.selection.kind),
          spec.selection.surface_only && spec.selection.kind != SelectionKind::node_set ? "surface " : "",
          mesh.n_nodes(), mesh.nodes.row(0).minCoeff(), mesh.nodes.row(1).minCoeff(), mesh.nodes.row(2).minCoeff(),
          mesh.nodes.row(0).maxCoeff(), mesh.nodes.row(1).maxCoeff(), mesh.nodes.row(2).maxCoeff());
    }
    for (Index node : itf.nodes) {
      const auto [it, inserted] = owner.emplace(node, out.size());
      if (!inserted) {
        throw input_error(
            "{}: interface '{}' selects node {} at ({:.4g}, {:.4g}, {:.4g}), which interface '{}' "
            "already ties; interface patches must not overlap",
            spec.where, spec.name, mesh.node_label(node), mesh.nodes(0, node), mesh.nodes(1, node), mesh.nodes(2, node),
            out[it->second].spec.name);
      }
    }
    check_master_near(mesh, itf);
    check_carries_motion(mesh, itf);
    if (spec.coupling == Coupling::rbe3) {
      itf.weights = Vector::Constant(static_cast<Index>(itf.nodes.size()), 1.0 / static_cast<double>(itf.nodes.size()));
    }
    out.push_back(std::move(itf));
  }
  return out;
}

Matrix rbe3_fit(const VolumeMesh& mesh, const Interface& itf) {
  const auto n_s = static_cast<Index>(itf.nodes.size());
  Matrix g(3 * n_s, 6);
  Vector w(3 * n_s);
  for (Index s = 0; s < n_s; ++s) {
    g.middleRows<3>(3 * s) = rigid_map(mesh.nodes.col(itf.nodes[static_cast<std::size_t>(s)]) - itf.spec.master);
    w.segment<3>(3 * s).setConstant(itf.weights[s]);
  }
  const Matrix gtw = g.transpose() * w.asDiagonal();
  return (gtw * g).ldlt().solve(gtw);
}

CouplingTransform build_coupling(const VolumeMesh& mesh, const std::vector<Interface>& interfaces) {
  const Index n_fe = mesh.n_dofs();
  // 1. Mark dependent FE DOFs and, for RBE3, choose which slave DOFs become dependent.
  std::vector<bool> dependent(static_cast<std::size_t>(n_fe), false);
  struct Rbe3Elimination {
    Eigen::MatrixXd weights;            // |c| x 3 n_s: u_m[c] = W u_s
    std::vector<Index> slave_dofs;      // FE DOFs of u_s
    std::vector<Index> dependent_cols;  // columns of W chosen dependent
  };
  std::vector<Rbe3Elimination> rbe3(interfaces.size());
  for (std::size_t k = 0; k < interfaces.size(); ++k) {
    const auto& itf = interfaces[k];
    if (itf.spec.coupling == Coupling::rbe2) {
      for (Index node : itf.nodes) {
        for (int i = 0; i < 3; ++i) dependent[static_cast<std::size_t>(3 * node + i)] = true;
      }
      continue;
    }
    const Matrix fit = rbe3_fit(mesh, itf);  // 6 x 3 n_s
    auto& elim = rbe3[k];
    for (int c = 0; c < 6; ++c) {
      if (itf.spec.dofs[static_cast<std::size_t>(c)]) {
        elim.weights.conservativeResize(elim.weights.rows() + 1, fit.cols());
        elim.weights.row(elim.weights.rows() - 1) = fit.row(c);
      }
    }
    for (Index node : itf.nodes) {
      for (int i = 0; i < 3; ++i) elim.slave_dofs.push_back(3 * node + i);
    }
    // Column-pivoted QR picks the best-conditioned set of slave DOFs to eliminate.
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(elim.weights);
    for (Index c = 0; c < elim.weights.rows(); ++c) {
      const Index col = qr.colsPermutation().indices()[c];
      elim.dependent_cols.push_back(col);
      dependent[static_cast<std::size_t>(elim.slave_dofs[static_cast<std::size_t>(col)])] = true;
    }
  }

  // 2. Independent numbering.
  CouplingTransform out;
  std::vector<Index> column(static_cast<std::size_t>(n_fe), -1);
  for (Index d = 0; d < n_fe; ++d) {
    if (!dependent[static_cast<std::size_t>(d)]) {
      column[static_cast<std::size_t>(d)] = static_cast<Index>(out.free_fe_dofs.size());
      out.free_fe_dofs.push_back(d);
    }
  }
  Index next = static_cast<Index>(out.free_fe_dofs.size());
  for (const auto& itf : interfaces) {
    out.master_offset.push_back(next);
    int local = 0;
    for (int c = 0; c < 6; ++c) {
      const bool chosen = itf.spec.dofs[static_cast<std::size_t>(c)];
      if (itf.spec.coupling == Coupling::rbe3 && !chosen) continue;
      if (chosen) {
        out.boundary.push_back(next + local);
        out.boundary_labels.push_back(itf.spec.name + ":" + k_dof_names[static_cast<std::size_t>(c)]);
      }
      ++local;
    }
    next += local;
  }

  // 3. Triplets of T.
  std::vector<Triplet> triplets;
  triplets.reserve(static_cast<std::size_t>(n_fe) + 64);
  for (Index d = 0; d < n_fe; ++d) {
    if (column[static_cast<std::size_t>(d)] >= 0) triplets.emplace_back(d, column[static_cast<std::size_t>(d)], 1.0);
  }
  for (std::size_t k = 0; k < interfaces.size(); ++k) {
    const auto& itf = interfaces[k];
    const Index m0 = out.master_offset[k];
    if (itf.spec.coupling == Coupling::rbe2) {
      for (Index node : itf.nodes) {
        const Eigen::Matrix<double, 3, 6> g = rigid_map(mesh.nodes.col(node) - itf.spec.master);
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 6; ++j) {
            if (g(i, j) != 0.0) triplets.emplace_back(3 * node + i, m0 + j, g(i, j));
          }
        }
      }
      continue;
    }
    // u_d = W_d^-1 (u_m - W_r u_r)
    const auto& elim = rbe3[k];
    const Index n_c = elim.weights.rows();
    Eigen::MatrixXd w_d(n_c, n_c);
    for (Index c = 0; c < n_c; ++c) w_d.col(c) = elim.weights.col(elim.dependent_cols[static_cast<std::size_t>(c)]);
    const Eigen::MatrixXd w_d_inv = w_d.fullPivLu().inverse();
    const Eigen::MatrixXd coupling_r = -w_d_inv * elim.weights;  // applied to all slave columns; dependent ones skipped
    for (Index c = 0; c < n_c; ++c) {
      const Index fe_dof = elim.slave_dofs[static_cast<std::size_t>(elim.dependent_cols[static_cast<std::size_t>(c)])];
      for (Index j = 0; j < n_c; ++j) {
        if (w_d_inv(c, j) != 0.0) triplets.emplace_back(fe_dof, m0 + j, w_d_inv(c, j));
      }
      for (std::size_t s = 0; s < elim.slave_dofs.size(); ++s) {
        const Index other = elim.slave_dofs[s];
        const Index col = column[static_cast<std::size_t>(other)];
        if (col < 0) continue;  // a dependent DOF of this coupling
        const double v = coupling_r(c, static_cast<Index>(s));
        if (v != 0.0) triplets.emplace_back(fe_dof, col, v);
      }
    }
  }
  out.T.resize(n_fe, next);
  out.T.setFromTriplets(triplets.begin(), triplets.end());
  out.T.makeCompressed();
  return out;
}

}  // namespace shimmy::mesh
