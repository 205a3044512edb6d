#include "mesh/fe_model.h"

// The fe.h5 file of a meshed part, and its summary: kept apart from the meshing
// (fe_model.cpp) so that the stages that only read fe.h5 do not link Gmsh and assimp
// (48 MB of resident memory and 0.14 s of start-up each).

#include "io/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace shimmy::mesh {
namespace {

const char* coupling_name(Coupling c) { return c == Coupling::rbe3 ? "rbe3" : "rbe2"; }

/// Symmetry of a CSC matrix with ascending rows (read_csc checks those): every stored
/// a_ij against a_ji, to `rtol` of the largest entry; also non-negative diagonals.
void check_symmetric(const SparseMatrix& a, const std::string& where, double rtol) {
  const double largest =
      a.nonZeros() > 0 ? Eigen::Map<const Vector>(a.valuePtr(), a.nonZeros()).cwiseAbs().maxCoeff() : 0.0;
  const auto* p = a.outerIndexPtr();
  const auto* r = a.innerIndexPtr();
  const double* v = a.valuePtr();
  for (Index j = 0; j < a.cols(); ++j) {
    for (auto k = p[j]; k < p[j + 1]; ++k) {
      const Index i = r[k];
      if (i == j) {
        if (v[k] < 0.0) throw input_error("{}: diagonal entry {} is {}: expected >= 0", where, j, v[k]);
        continue;
      }
      const auto* begin = r + p[i];
      const auto* end = r + p[i + 1];
      const auto* hit = std::lower_bound(begin, end, static_cast<int>(j));
      const double mirror = (hit != end && *hit == j) ? v[hit - r] : 0.0;
      if (std::abs(v[k] - mirror) > rtol * largest) {
        throw input_error(
            "{}: not symmetric: entry ({}, {}) = {:.17g} but ({}, {}) = {:.17g} (expected equal to {:.0e} "
            "of the largest entry, {:.6g})",
            where, i, j, v[k], j, i, mirror, rtol, largest);
      }
    }
  }
}

/// K or M of an fe.h5 file, checked to be n_dofs x n_dofs and symmetric.
SparseMatrix read_fe_matrix(const io::h5::Group& root, const char* name, const std::filesystem::path& path,
                            Index n_dofs) {
  SparseMatrix a = root.read_csc(name);
  if (a.rows() != n_dofs || a.cols() != n_dofs) {
    throw input_error("{}: {} must be {} x {} (3 DOFs per node), found {} x {}", path.string(), name, n_dofs, n_dofs,
                      a.rows(), a.cols());
  }
  // shimmy-mesh assembles both triangles from symmetric element matrices: any asymmetry
  // beyond round-off is damage, and the reduction (which reads one triangle) would hide it.
  check_symmetric(a, fmt::format("{}:/{}", path.string(), name), 1e-10);
  return a;
}

}  // namespace

std::string summary(const FeModel& model) {
  std::string s;
  const auto& m = model.mass;
  s += fmt::format("part '{}': {} nodes, {} elements", model.part_name, model.mesh.n_nodes(), model.mesh.n_elements());
  for (const auto& b : model.mesh.blocks) s += fmt::format(" [{} {}]", b.size(), element_name(b.type));
  s += fmt::format(", {} DOFs\n", model.mesh.n_dofs());
  s += fmt::format("material '{}': E = {:.4g} Pa, nu = {:.4g}, rho = {:.6g} kg/m^3\n", model.material.name,
                   model.material.youngs_modulus, model.material.poisson_ratio, model.material.density);
  s += fmt::format("mass {:.6g} kg, centre of mass ({:.6g}, {:.6g}, {:.6g}) m\n", m.mass, m.center_of_mass[0],
                   m.center_of_mass[1], m.center_of_mass[2]);
  s += fmt::format("inertia about the centre of mass [kg m^2]:\n");
  for (int r = 0; r < 3; ++r) {
    s += fmt::format("  {:12.6g} {:12.6g} {:12.6g}\n", m.inertia(r, 0), m.inertia(r, 1), m.inertia(r, 2));
  }
  if (model.quality.mean_ratio.size() > 0) {
    const auto& q = model.quality.mean_ratio;
    const Index n_poor = (q.array() < 0.1).count();
    s += fmt::format("element quality (mean ratio, 1 = regular): min {:.3f}, mean {:.3f}, {} below 0.1\n", q.minCoeff(),
                     q.mean(), n_poor);
  }
  for (std::size_t k = 0; k < model.interfaces.size(); ++k) {
    const auto& itf = model.interfaces[k];
    std::vector<std::string> dofs;
    for (int c = 0; c < 6; ++c) {
      if (itf.spec.dofs[static_cast<std::size_t>(c)]) dofs.emplace_back(k_dof_names[static_cast<std::size_t>(c)]);
    }
    s += fmt::format("interface '{}': {} on {} nodes, master ({:.6g}, {:.6g}, {:.6g}) m, boundary DOFs {}\n",
                     itf.spec.name, coupling_name(itf.spec.coupling), itf.nodes.size(), itf.spec.master[0],
                     itf.spec.master[1], itf.spec.master[2], fmt::join(dofs, " "));
  }
  s += fmt::format("boundary DOFs: {} of {} independent DOFs", model.coupling.boundary.size(),
                   model.coupling.n_independent());
  return s;
}

void write_fe_file(const std::filesystem::path& path, const FeModel& model, io::Provenance provenance) {
  provenance.schema = k_fe_schema;
  provenance.schema_version = k_fe_schema_version;
  io::h5::write_file_atomically(path, [&](io::h5::Group& root) {
    write_provenance(root, provenance);
    root.set_attribute("part", std::string_view(model.part_name));
    const auto n_nodes = static_cast<std::uint64_t>(model.mesh.n_nodes());
    root.write("nodes", std::span<const double>(model.mesh.nodes.data(), 3 * n_nodes), {n_nodes, 3}, "(n_nodes, 3)",
               "node coordinates [m]");
    root.write("node_ids", std::span<const std::int64_t>(model.mesh.node_ids.data(), model.mesh.node_ids.size()),
               {model.mesh.node_ids.size()}, "(n_nodes,)", "node labels in the source mesh");

    io::h5::Group elements = root.create_group("elements");
    for (const auto& block : model.mesh.blocks) {
      io::h5::Group g = elements.create_group(std::string(element_name(block.type)));
      const auto n = static_cast<std::uint64_t>(block.size());
      const auto per = static_cast<std::uint64_t>(n_element_nodes(block.type));
      g.write("connectivity", std::span<const std::int64_t>(block.connectivity.data(), n * per), {n, per},
              "(n_elements, n_element_nodes)", "0-based node indices, Abaqus/CalculiX node order");
      g.write("ids", std::span<const std::int64_t>(block.ids.data(), block.ids.size()), {block.ids.size()},
              "(n_elements,)", "element labels in the source mesh");
    }

    io::h5::Group material = root.create_group("material");
    material.set_attribute("name", std::string_view(model.material.name));
    material.set_attribute("E", model.material.youngs_modulus);
    material.set_attribute("nu", model.material.poisson_ratio);
    material.set_attribute("rho", model.material.density);

    root.write_csc("K", model.matrices.stiffness, "stiffness [N/m], DOF 3*node + component, both triangles");
    root.write_csc("M", model.matrices.mass, "consistent mass [kg], same numbering as K");
    root.write_vector("M_lumped", model.matrices.lumped_mass, "(n_dof,)", "HRZ-lumped diagonal mass [kg]");

    io::h5::Group interfaces = root.create_group("interfaces");
    for (const auto& itf : model.interfaces) {
      io::h5::Group g = interfaces.create_group(itf.spec.name);
      g.set_attribute("coupling", std::string_view(coupling_name(itf.spec.coupling)));
      g.set_attribute("master", std::span<const double>(itf.spec.master.data(), 3));
      std::vector<std::string> dofs;
      for (int c = 0; c < 6; ++c) {
        if (itf.spec.dofs[static_cast<std::size_t>(c)]) dofs.emplace_back(k_dof_names[static_cast<std::size_t>(c)]);
      }
      g.set_attribute("dofs", dofs);
      g.write("nodes", std::span<const std::int64_t>(itf.nodes.data(), itf.nodes.size()), {itf.nodes.size()},
              "(n_selected,)", "0-based indices of the tied FE nodes");
      if (itf.weights.size() > 0) g.write_vector("weights", itf.weights, "(n_selected,)", "RBE3 weights, sum 1");
    }

    io::h5::Group coupling = root.create_group("coupling");
    coupling.write_csc("T", model.coupling.T, "u = T u_hat: FE DOFs from the independent DOFs");
    coupling.write("boundary",
                   std::span<const std::int64_t>(model.coupling.boundary.data(), model.coupling.boundary.size()),
                   {model.coupling.boundary.size()}, "(n_boundary,)", "independent-DOF indices of the boundary DOFs");
    coupling.write_strings("boundary_labels", model.coupling.boundary_labels, "interface:dof of each boundary DOF");
    coupling.write(
        "master_offset",
        std::span<const std::int64_t>(model.coupling.master_offset.data(), model.coupling.master_offset.size()),
        {model.coupling.master_offset.size()}, "(n_interfaces,)",
        "first independent index of each interface's master DOFs (interface order as in /interfaces attribute "
        "'order')");
    std::vector<std::string> order;
    for (const auto& itf : model.interfaces) order.push_back(itf.spec.name);
    coupling.set_attribute("interface_order", order);

    io::h5::Group mass = root.create_group("mass_properties");
    mass.set_attribute("mass", model.mass.mass);
    mass.set_attribute("center_of_mass", std::span<const double>(model.mass.center_of_mass.data(), 3));
    mass.write_matrix("inertia", model.mass.inertia, "(3, 3)", "inertia tensor about the centre of mass [kg m^2]");
    mass.write_matrix("rigid_body_mass", model.mass.rigid_body_mass, "(6, 6)", "R^T M R about the origin");

    io::h5::Group quality = root.create_group("quality");
    quality.write_vector("mean_ratio", model.quality.mean_ratio, "(n_elements,)", "1 = regular tetrahedron");
    quality.write_vector("jacobian_ratio", model.quality.jacobian_ratio, "(n_elements,)", "min/max det J");
  });
}

SparseMatrix read_fe_mass_matrix(const std::filesystem::path& path, Index n_dofs) {
  const io::h5::File file = io::h5::File::open(path);
  const io::h5::Group root = file.root();
  io::check_schema(root, k_fe_schema, k_fe_schema_version);
  return read_fe_matrix(root, "M", path, n_dofs);
}

FeModel read_fe_file(const std::filesystem::path& path, FeFileMatrices matrices) {
  const io::h5::File file = io::h5::File::open(path);
  const io::h5::Group root = file.root();
  io::check_schema(root, k_fe_schema, k_fe_schema_version);
  FeModel model;
  model.part_name = root.string_attribute("part");
  model.mesh.source = path.string();
  const Matrix nodes = root.read_matrix("nodes", -1, 3);
  if (!nodes.allFinite()) throw input_error("{}: /nodes holds NaN or Inf coordinates", path.string());
  model.mesh.nodes = nodes.transpose();
  const auto ids = root.read_ints("node_ids");
  model.mesh.node_ids.assign(ids.begin(), ids.end());
  const io::h5::Group elements = root.open_group("elements");
  for (const auto& name : elements.children()) {
    const auto type = element_type_from_name(name);
    if (!type) throw input_error("{}: unknown element block '{}'", elements.where(), name);
    const io::h5::Group g = elements.open_group(name);
    std::vector<std::uint64_t> dims;
    const auto conn = g.read_ints("connectivity", &dims);
    if (dims.size() != 2 || dims[1] != static_cast<std::uint64_t>(n_element_nodes(*type))) {
      throw input_error("{}: connectivity has the wrong shape for {}", g.where(), name);
    }
    ElementBlock block;
    block.type = *type;
    block.connectivity = Eigen::Map<const Eigen::Matrix<Index, Eigen::Dynamic, Eigen::Dynamic>>(
        conn.data(), static_cast<Index>(dims[1]), static_cast<Index>(dims[0]));
    if (block.connectivity.size() > 0 &&
        (block.connectivity.minCoeff() < 0 || block.connectivity.maxCoeff() >= model.mesh.n_nodes())) {
      throw input_error("{}: connectivity refers to nodes outside 0..{}", g.where(), model.mesh.n_nodes() - 1);
    }
    const auto eids = g.read_ints("ids");
    block.ids.assign(eids.begin(), eids.end());
    model.mesh.blocks.push_back(std::move(block));
  }
  const io::h5::Group material = root.open_group("material");
  model.material.name = material.string_attribute("name");
  model.material.youngs_modulus = material.double_attribute("E");
  model.material.poisson_ratio = material.double_attribute("nu");
  model.material.density = material.double_attribute("rho");

  const Index n_dof = model.mesh.n_dofs();
  model.matrices.stiffness = read_fe_matrix(root, "K", path, n_dof);
  if (matrices == FeFileMatrices::stiffness_and_mass) model.matrices.mass = read_fe_matrix(root, "M", path, n_dof);
  model.matrices.lumped_mass = root.read_vector("M_lumped", n_dof);
  for (Index k = 0; k < model.matrices.lumped_mass.size(); ++k)
    if (!(model.matrices.lumped_mass[k] >= 0.0 && std::isfinite(model.matrices.lumped_mass[k])))
      throw input_error("{}: /M_lumped[{}] = {}: expected finite nodal masses >= 0 [kg]", path.string(), k,
                        model.matrices.lumped_mass[k]);

  const io::h5::Group coupling = root.open_group("coupling");
  model.coupling.T = coupling.read_csc("T");
  if (model.coupling.T.rows() != n_dof) throw input_error("{}: /coupling/T must have {} rows", path.string(), n_dof);
  const auto boundary = coupling.read_ints("boundary");
  model.coupling.boundary.assign(boundary.begin(), boundary.end());
  {
    std::vector<bool> seen(static_cast<std::size_t>(model.coupling.T.cols()), false);
    for (Index b : model.coupling.boundary) {
      if (b < 0 || b >= model.coupling.T.cols())
        throw input_error("{}: /coupling/boundary index {} out of range 0..{}", path.string(), b,
                          model.coupling.T.cols() - 1);
      if (seen[static_cast<std::size_t>(b)])
        throw input_error("{}: /coupling/boundary lists independent DOF {} twice", path.string(), b);
      seen[static_cast<std::size_t>(b)] = true;
    }
  }
  model.coupling.boundary_labels = coupling.read_strings("boundary_labels");
  if (model.coupling.boundary_labels.size() != model.coupling.boundary.size())
    throw input_error("{}: /coupling/boundary_labels has {} entries, /coupling/boundary {}", path.string(),
                      model.coupling.boundary_labels.size(), model.coupling.boundary.size());
  const auto offsets = coupling.read_ints("master_offset");
  model.coupling.master_offset.assign(offsets.begin(), offsets.end());
  {
    // The first independent DOFs are the uncoupled FE DOFs in increasing order (identity
    // rows of T), the masters' DOFs follow (mesh/interface.h): rebuild that list.
    const Index n_hat = model.coupling.T.cols();
    const Index n_free = model.coupling.master_offset.empty() ? n_hat : model.coupling.master_offset.front();
    if (n_free < 0 || n_free > n_hat)
      throw input_error("{}: /coupling/master_offset {} out of range", path.string(), n_free);
    const Eigen::SparseMatrix<double, Eigen::RowMajor, int> rows = model.coupling.T;
    auto& free = model.coupling.free_fe_dofs;
    free.clear();
    free.reserve(static_cast<std::size_t>(n_free));
    for (Index d = 0; d < n_dof; ++d) {
      const int begin = rows.outerIndexPtr()[d], end = rows.outerIndexPtr()[d + 1];
      if (end - begin != 1 || rows.valuePtr()[begin] != 1.0 || rows.innerIndexPtr()[begin] >= n_free) continue;
      if (rows.innerIndexPtr()[begin] != static_cast<int>(free.size())) {
        throw input_error("{}: /coupling/T: uncoupled FE DOF {} maps to independent DOF {}, expected {}", path.string(),
                          d, rows.innerIndexPtr()[begin], free.size());
      }
      free.push_back(d);
    }
    if (static_cast<Index>(free.size()) != n_free) {
      throw input_error("{}: /coupling/T has {} uncoupled FE DOFs, expected {} (master_offset)", path.string(),
                        free.size(), n_free);
    }
  }

  const io::h5::Group interfaces = root.open_group("interfaces");
  for (const auto& name : coupling.strings_attribute("interface_order")) {
    const io::h5::Group g = interfaces.open_group(name);
    Interface itf;
    itf.spec.name = name;
    const std::string coupling_kind = g.string_attribute("coupling");
    if (coupling_kind != "rbe2" && coupling_kind != "rbe3")
      throw input_error("{}: coupling '{}': expected rbe2 or rbe3", g.where(), coupling_kind);
    itf.spec.coupling = coupling_kind == "rbe3" ? Coupling::rbe3 : Coupling::rbe2;
    const auto master = g.doubles_attribute("master");
    if (master.size() != 3) throw input_error("{}: 'master' must hold 3 coordinates", g.where());
    itf.spec.master = Vector3(master[0], master[1], master[2]);
    for (const auto& d : g.strings_attribute("dofs")) {
      const auto it = std::find(k_dof_names.begin(), k_dof_names.end(), d);
      if (it == k_dof_names.end()) throw input_error("{}: unknown DOF '{}'", g.where(), d);
      itf.spec.dofs[static_cast<std::size_t>(it - k_dof_names.begin())] = true;
    }
    const auto nodes_sel = g.read_ints("nodes");
    itf.nodes.assign(nodes_sel.begin(), nodes_sel.end());
    if (itf.nodes.empty()) throw input_error("{}: 'nodes' is empty; an interface needs at least one node", g.where());
    for (Index node : itf.nodes)
      if (node < 0 || node >= model.mesh.n_nodes())
        throw input_error("{}: 'nodes' holds {}, outside the mesh's nodes 0..{}", g.where(), node,
                          model.mesh.n_nodes() - 1);
    if (g.contains("weights")) {
      itf.weights = g.read_vector("weights");
      if (itf.weights.size() != static_cast<Index>(itf.nodes.size()))
        throw input_error("{}: 'weights' has {} entries for {} nodes", g.where(), itf.weights.size(), itf.nodes.size());
      if (!itf.weights.allFinite() || itf.weights.minCoeff() < 0.0)
        throw input_error("{}: 'weights' must be finite and >= 0", g.where());
    } else if (itf.spec.coupling == Coupling::rbe3) {
      throw input_error("{}: an rbe3 interface needs its 'weights'", g.where());
    }
    model.interfaces.push_back(std::move(itf));
  }
  if (model.coupling.master_offset.size() != model.interfaces.size())
    throw input_error("{}: /coupling/master_offset has {} entries for {} interfaces", path.string(),
                      model.coupling.master_offset.size(), model.interfaces.size());
  // The masters' chosen DOFs follow the uncoupled FE DOFs, interface by interface, inside
  // the independent DOFs: each master's block must fit before the next one begins.
  for (std::size_t k = 0; k < model.interfaces.size(); ++k) {
    const Index at = model.coupling.master_offset[k];
    const Index size = std::count(model.interfaces[k].spec.dofs.begin(), model.interfaces[k].spec.dofs.end(), true);
    const Index lo =
        k == 0 ? 0
               : model.coupling.master_offset[k - 1] + std::count(model.interfaces[k - 1].spec.dofs.begin(),
                                                                  model.interfaces[k - 1].spec.dofs.end(), true);
    if (at < lo || at + size > model.coupling.T.cols())
      throw input_error(
          "{}: /coupling/master_offset[{}] = {}: interface '{}' needs {} DOFs from at least {} within "
          "the {} independent DOFs",
          path.string(), k, at, model.interfaces[k].spec.name, size, lo, model.coupling.T.cols());
  }

  const io::h5::Group mass = root.open_group("mass_properties");
  model.mass.mass = mass.double_attribute("mass");
  const auto com = mass.doubles_attribute("center_of_mass");
  if (com.size() == 3) model.mass.center_of_mass = Vector3(com[0], com[1], com[2]);
  model.mass.inertia = mass.read_matrix("inertia", 3, 3);
  model.mass.rigid_body_mass = mass.read_matrix("rigid_body_mass", 6, 6);
  const io::h5::Group quality = root.open_group("quality");
  model.quality.mean_ratio = quality.read_vector("mean_ratio");
  model.quality.jacobian_ratio = quality.read_vector("jacobian_ratio");
  return model;
}

}  // namespace shimmy::mesh
