#include "assemble/budget.h"

#include "assemble/joints/registry.h"
#include "io/dense.h"

#include <fmt/format.h>
#include <Eigen/QR>

namespace shimmy::assemble {
namespace {

int rank_of(const Matrix& a) {
  if (a.rows() == 0) return 0;
  Eigen::FullPivHouseholderQR<Matrix> qr(a);
  qr.setThreshold(1e-10);
  return static_cast<int>(qr.rank());
}

/// Phi_v at (u, p), each row normalised.
Matrix normalised_constraint_jacobian(const Multibody& mb, std::span<const double> u, std::span<const double> p) {
  Matrix phi_v;
  mb.constraint_jacobian(u, p, phi_v);
  // Scale columns: translations in m, rotations in rad; normalise rows.
  for (int i = 0; i < phi_v.rows(); ++i) {
    const double n = phi_v.row(i).norm();
    if (n > 0) phi_v.row(i) /= n;
  }
  return phi_v;
}

/// The joints whose equations depend on earlier joints' (rank of the rows up to each joint),
/// with the rank of all of them.
int redundant_by_joint(const Model& m, const Matrix& phi_v, std::vector<std::string>& redundant) {
  int row = 0, rank = 0;
  for (const Joint& j : m.joints) {
    const int k = j.equations();
    const int r = rank_of(phi_v.topRows(row + k));
    if (r - rank < k)
      redundant.push_back(fmt::format("joint '{}' ({}, {}): {} of its {} equations depend on earlier joints", j.name,
                                      joint_kind_name(j.kind), j.source, k - (r - rank), k));
    rank = r;
    row += k;
  }
  return rank;
}

}  // namespace

std::vector<std::string> redundant_joints(const Multibody& mb, std::span<const double> u, std::span<const double> p) {
  const Matrix phi_v = normalised_constraint_jacobian(mb, u, p);
  std::vector<std::string> redundant;
  if (rank_of(phi_v) < phi_v.rows()) redundant_by_joint(mb.model(), phi_v, redundant);
  return redundant;
}

Budget dof_budget(const Multibody& mb, std::span<const double> u, std::span<const double> p) {
  const Model& m = mb.model();
  const Layout& l = mb.layout();
  Budget b;
  b.bodies = l.bodies;
  b.body_coordinates = 7 * l.bodies;
  b.modal_coordinates = l.modal_coordinates();
  b.extra_joint_coordinates = l.curve_coordinates;
  b.generalized = b.body_coordinates + l.modal_coordinates() + l.curve_coordinates;
  b.euler_constraints = l.bodies;
  b.joint_constraints = l.joint_equations;
  b.constraints = b.euler_constraints + b.joint_constraints;
  b.tire_states = 2 * l.tires;
  const Matrix phi_v = normalised_constraint_jacobian(mb, u, p);
  const int rank = redundant_by_joint(m, phi_v, b.redundant);
  b.rank = rank;
  b.independent = b.generalized - b.euler_constraints - b.rank;
  b.states = 2 * b.independent;
  b.independent_states = b.states + b.tire_states;
  // Free motion: the kernel of Phi_v, and which bodies move in it.
  std::vector<int> constrained(l.bodies, 0);
  for (const Joint& j : m.joints)
    for (int mk : {j.marker_i, j.marker_j})
      if (m.markers[mk].body >= 0) constrained[m.markers[mk].body] = 1;
  Matrix kernel;
  const int cols = static_cast<int>(phi_v.cols());
  if (phi_v.rows() == 0) {
    kernel = Matrix::Identity(cols, cols);
  } else {
    kernel = dense::svd(phi_v, false, true).v.rightCols(cols - rank);
  }
  std::vector<int> col_of(l.bodies, 0);
  for (int body = 1; body < l.bodies; ++body) col_of[body] = col_of[body - 1] + l.velocities(body - 1);
  for (int body = 0; body < l.bodies; ++body) {
    if (!constrained[body]) {
      b.free_motion.push_back(fmt::format("body '{}' has no joint: free-floating (6 DOFs)", m.bodies[body].name));
      continue;
    }
    const double part = kernel.middleRows(col_of[body], 6).norm();  // rigid motion of the body
    if (part > 1e-8)
      b.free_motion.push_back(
          fmt::format("body '{}' moves in the model's {} free DOF(s)", m.bodies[body].name, b.independent));
  }
  return b;
}

std::string format_budget(const Budget& b) {
  std::string s;
  s += fmt::format("  bodies x 7                    {:5d}  ({} bodies)\n", b.body_coordinates, b.bodies);
  s += fmt::format("  + modal coordinates           {:5d}\n", b.modal_coordinates);
  s += fmt::format("  + extra joint coordinates     {:5d}\n", b.extra_joint_coordinates);
  s += fmt::format("  = generalized coordinates     {:5d}\n", b.generalized);
  s += fmt::format("  Euler constraints             {:5d}\n", b.euler_constraints);
  s += fmt::format("  joint and driver constraints  {:5d}  (rank {})\n", b.joint_constraints, b.rank);
  s += fmt::format("  independent coordinates       {:5d}\n", b.independent);
  s += fmt::format("  states (2 x independent)      {:5d}\n", b.states);
  s += fmt::format("  + tire states                 {:5d}\n", b.tire_states);
  s += fmt::format("  = independent states          {:5d}\n", b.independent_states);
  return s;
}

}  // namespace shimmy::assemble
