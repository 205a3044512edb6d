#pragma once
/// \file Interfaces: a named master node at given coordinates, with the boundary DOFs the
/// multibody model attaches to, tied to a patch of FE nodes by RBE2 (rigid) or RBE3
/// (interpolating) coupling. The couplings become one sparse transformation u = T u_hat
/// from the independent DOFs u_hat (FE DOFs left free, then each master's DOFs) to all FE DOFs.

#include "io/eigen_types.h"
#include "mesh/volume_mesh.h"

#include <array>
#include <string>
#include <vector>

namespace shimmy::mesh {

enum class Coupling { rbe2, rbe3 };

enum class SelectionKind { sphere, cylinder, box, node_set };

/// Which FE nodes an interface ties to its master.
struct Selection {
  SelectionKind kind = SelectionKind::sphere;
  Vector3 center = Vector3::Zero();  ///< sphere centre, or a point on the cylinder axis
  double radius = 0.0;               ///< sphere or cylinder radius [m]
  Vector3 axis = Vector3::UnitZ();   ///< cylinder axis direction
  double tolerance = 0.0;            ///< cylinder: |distance to axis - radius| <= tolerance [m]
  double axial_min = -1e300;         ///< cylinder: range of the axial coordinate from `center` [m]
  double axial_max = 1e300;
  Vector3 box_min = Vector3::Zero();  ///< box corners [m]
  Vector3 box_max = Vector3::Zero();
  std::string node_set;      ///< named set of the volume mesh
  bool surface_only = true;  ///< geometric selections keep boundary-surface nodes only
};

/// DOF names in master order: translations ux, uy, uz, rotations rx, ry, rz.
inline constexpr std::array<const char*, 6> k_dof_names = {"ux", "uy", "uz", "rx", "ry", "rz"};

struct InterfaceSpec {
  std::string name;
  Vector3 master = Vector3::Zero();  ///< master node position [m]
  std::array<bool, 6> dofs{};        ///< boundary DOFs of the master
  Coupling coupling = Coupling::rbe2;
  Selection selection;
  std::string where;  ///< "file:line" of the definition, for messages
  [[nodiscard]] int n_dofs() const;
};

struct Interface {
  InterfaceSpec spec;
  std::vector<Index> nodes;  ///< selected FE nodes (sorted)
  Vector weights;            ///< RBE3 weights per node (sum 1); empty for RBE2
};

/// Nodes matched by a selection (`boundary` flags from boundary_nodes()).
[[nodiscard]] std::vector<Index> select_nodes(const VolumeMesh& mesh, const std::vector<bool>& boundary,
                                              const Selection& selection);

/// Selects each interface's nodes and checks it: a selection with no node, a node claimed
/// by two interfaces, or a patch that cannot carry the master's motion (a single node or
/// collinear nodes under a master with rotations) is an InputError naming the interface.
[[nodiscard]] std::vector<Interface> build_interfaces(const VolumeMesh& mesh, const std::vector<InterfaceSpec>& specs);

/// u = T u_hat. Independent DOFs: free FE DOFs in increasing order, then per interface its
/// master DOFs (RBE2: all six, so the unchosen ones stay internal; RBE3: the chosen ones).
struct CouplingTransform {
  SparseMatrix T;                            ///< n_fe_dof x n_independent
  std::vector<Index> boundary;               ///< independent-DOF indices of the boundary DOFs
  std::vector<std::string> boundary_labels;  ///< "interface:ux", ... (boundary order)
  std::vector<Index> master_offset;          ///< first independent index of each interface's master
  std::vector<Index> free_fe_dofs;           ///< FE DOF of each of the first n_free independent DOFs
  [[nodiscard]] Index n_independent() const { return T.cols(); }
};

[[nodiscard]] CouplingTransform build_coupling(const VolumeMesh& mesh, const std::vector<Interface>& interfaces);

/// RBE3 weighted least-squares rigid fit of an interface's patch: the 6 x (3 n_selected)
/// matrix F with [u_m; theta_m] = F u_s, F = (G^T W G)^-1 G^T W.
[[nodiscard]] Matrix rbe3_fit(const VolumeMesh& mesh, const Interface& itf);

/// 3 x 6 rigid-body map of a point at offset r from the master: [I, -[r]x].
[[nodiscard]] Eigen::Matrix<double, 3, 6> rigid_map(const Vector3& r);

}  // namespace shimmy::mesh
