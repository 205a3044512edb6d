#include "reduce/modes_file.h"

#include "io/atomic_output.h"

#include "io/error.h"

#include <fmt/format.h>

#include <fstream>

namespace shimmy::reduce {
namespace {

/// ParaView view of the mode shapes: a VTKHDF 1.0 unstructured grid (ParaView >= 5.10,
/// VTK >= 9.1 read it natively), one point-data vector per mode.
void write_vtkhdf(const std::filesystem::path& path, const mesh::FeModel& model, const ModeSet& modes) {
  io::h5::write_file(path, [&](io::h5::Group& root) {
    io::h5::Group vtk = root.create_group("VTKHDF");
    const std::int64_t version[2] = {1, 0};
    vtk.set_attribute("Version", std::span<const std::int64_t>(version, 2));
    vtk.set_attribute("Type", std::string_view("UnstructuredGrid"));
    const auto n_points = static_cast<std::uint64_t>(model.mesh.n_nodes());
    std::vector<std::uint8_t> types;
    std::vector<std::int64_t> offsets{0};
    std::vector<std::int64_t> connectivity;
    for (const auto& block : model.mesh.blocks) {
      std::uint8_t vtk_type = 0;
      switch (block.type) {
        case mesh::ElementType::tet4:
          vtk_type = 10;
          break;  // VTK_TETRA
        case mesh::ElementType::tet10:
          vtk_type = 24;
          break;  // VTK_QUADRATIC_TETRA
        case mesh::ElementType::hex8:
          vtk_type = 12;
          break;  // VTK_HEXAHEDRON
        case mesh::ElementType::hex20:
        case mesh::ElementType::hex20r:
          vtk_type = 25;
          break;  // VTK_QUADRATIC_HEXAHEDRON
      }
      // VTK's node order equals Abaqus's for these four types.
      for (Index e = 0; e < block.size(); ++e) {
        types.push_back(vtk_type);
        for (Index a = 0; a < block.connectivity.rows(); ++a) connectivity.push_back(block.connectivity(a, e));
        offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
      }
    }
    const std::int64_t n_conn[1] = {static_cast<std::int64_t>(connectivity.size())};
    const std::int64_t n_pts[1] = {static_cast<std::int64_t>(n_points)};
    const std::int64_t n_cells[1] = {static_cast<std::int64_t>(types.size())};
    vtk.write("NumberOfConnectivityIds", std::span<const std::int64_t>(n_conn, 1), {1}, "(n_pieces,)");
    vtk.write("NumberOfPoints", std::span<const std::int64_t>(n_pts, 1), {1}, "(n_pieces,)");
    vtk.write("NumberOfCells", std::span<const std::int64_t>(n_cells, 1), {1}, "(n_pieces,)");
    vtk.write("Points", std::span<const double>(model.mesh.nodes.data(), 3 * n_points), {n_points, 3}, "(n_points, 3)");
    vtk.write("Types", std::span<const std::uint8_t>(types), {types.size()}, "(n_cells,)");
    vtk.write("Offsets", std::span<const std::int64_t>(offsets), {offsets.size()}, "(n_cells + 1,)");
    vtk.write("Connectivity", std::span<const std::int64_t>(connectivity), {connectivity.size()}, "(n_connectivity,)");
    io::h5::Group point_data = vtk.create_group("PointData");
    const Vector hz = modes.frequencies_hz();
    for (Index k = 0; k < modes.n_modes(); ++k) {
      const Vector column = modes.psi.col(k);
      point_data.write(fmt::format("mode_{:02d}_{:.1f}Hz", k + 1, hz[k]),
                       std::span<const double>(column.data(), static_cast<std::size_t>(column.size())), {n_points, 3},
                       "(n_points, 3)");
    }
  });
}

}  // namespace

Vector node_masses(const mesh::FeModel& model) {
  Vector m(model.mesh.n_nodes());
  for (Index i = 0; i < m.size(); ++i) m[i] = model.matrices.lumped_mass[3 * i];
  return m;
}

FrequencyTable frequency_table(const ModeSet& modes) {
  FrequencyTable t;
  for (Index k = 0; k < modes.fixed_interface_hz.size(); ++k) {
    t.push_back({"fixed_interface", static_cast<int>(k + 1), modes.fixed_interface_hz[k]});
  }
  const Vector f = modes.frequencies_hz();
  for (Index k = 0; k < f.size(); ++k) t.push_back({"reduced_free_free", static_cast<int>(k + 1), f[k]});
  for (Index k = 0; k < modes.free_free_hz.size(); ++k) {
    t.push_back({"full_free_free", static_cast<int>(k + 1), modes.free_free_hz[k]});
  }
  return t;
}

void write_modes_file(io::OutputSet& outputs, const std::filesystem::path& path, const mesh::FeModel& model,
                      const ModeSet& modes, const Invariants& inv, const io::Provenance& provenance, bool view) {
  const Index n_m = modes.n_modes();
  io::h5::write_file(outputs.add(path), [&](io::h5::Group& root) {
    write_provenance(root, provenance);
    root.set_attribute("part", std::string_view(model.part_name));
    root.set_attribute("n_modes", static_cast<std::int64_t>(n_m));
    root.set_attribute("n_boundary", static_cast<std::int64_t>(modes.n_boundary));
    root.set_attribute("n_fixed_interface_modes", static_cast<std::int64_t>(modes.n_fixed));
    const auto n_nodes = static_cast<std::uint64_t>(model.mesh.n_nodes());
    root.write("nodes", std::span<const double>(model.mesh.nodes.data(), 3 * n_nodes), {n_nodes, 3}, "(n_nodes, 3)",
               "undeformed node positions in the part frame [m]");
    root.write_vector("node_mass", node_masses(model), "(n_nodes,)", "HRZ-lumped nodal masses [kg]");

    io::h5::Group cb = root.create_group("craig_bampton");
    cb.write_matrix("K", modes.k_cb, "(n_b + n_k, n_b + n_k)", "Psi_CB^T K Psi_CB");
    cb.write_matrix("M", modes.m_cb, "(n_b + n_k, n_b + n_k)", "Psi_CB^T M Psi_CB");
    cb.write_strings("boundary_labels", modes.boundary_labels, "interface:dof of the first n_b coordinates");
    cb.write_vector("fixed_interface_hz", modes.fixed_interface_hz, "(n_k,)", "fixed-interface frequencies [Hz]");
    cb.write_matrix("psi", modes.psi_cb, "(n_dof, n_b + n_k)", "constraint and fixed-interface modes at the FE DOFs");

    io::h5::Group ms = root.create_group("modes");
    ms.write_matrix("psi", modes.psi, "(n_dof, n_modes)", "elastic mode shapes at the FE DOFs (3 * node + component)");
    ms.write_vector("omega2", modes.omega2, "(n_modes,)", "eigenvalues [rad^2/s^2]");
    ms.write_vector("frequency_hz", modes.frequencies_hz(), "(n_modes,)", "free-free reduced frequencies [Hz]");
    ms.write_matrix("xi", modes.xi, "(n_b + n_k, n_modes)", "orthogonalised vectors Xi_fl in CB coordinates");
    ms.write_vector("modal_mass", Vector::Ones(n_m), "(n_modes,)", "mass-normalised: 1");
    ms.write_vector("modal_stiffness", modes.omega2, "(n_modes,)",
                    "diag(Psi^T K Psi) = omega^2 of the mass-normalised modes [1/s^2]");
    ms.write_vector("modal_damping", modes.damping_ratio.size() == n_m ? modes.damping_ratio : Vector::Zero(n_m),
                    "(n_modes,)", "modal damping ratios (--damping)");

    io::h5::Group masters = root.create_group("masters");
    std::vector<std::string> names;
    Matrix positions(static_cast<Index>(model.interfaces.size()), 3);
    for (std::size_t m = 0; m < model.interfaces.size(); ++m) {
      names.push_back(model.interfaces[m].spec.name);
      positions.row(static_cast<Index>(m)) = model.interfaces[m].spec.master.transpose();
    }
    masters.write_strings("names", names);
    masters.write_matrix("positions", positions, "(n_interfaces, 3)", "master node positions [m]");
    masters.write_matrix("psi", modes.psi_masters, "(6 n_interfaces, n_modes)",
                         "master ux uy uz rx ry rz per interface, in interface order");

    io::h5::Group rigid = root.create_group("rigid_removed");
    rigid.write_vector("omega2", modes.rigid_omega2, "(n_rigid,)", "eigenvalues of the removed vectors");
    rigid.write_vector("projection", modes.rigid_projection, "(n_rigid,)", "mass-weighted projection on rigid motions");
    rigid.write_matrix("xi", modes.rigid_xi, "(n_b + n_k, n_rigid)", "removed vectors in CB coordinates");

    io::h5::Group iv = root.create_group("invariants");
    iv.set_attribute("mass", inv.mass);
    iv.write_vector("first_moment", inv.first_moment, "(3,)", "sum m_i x_i [kg m]");
    iv.write_matrix("inertia", inv.inertia, "(3, 3)", "about the part-frame origin [kg m^2]");
    iv.write_matrix("S_psi", inv.s_psi, "(3, n_modes)", "sum m_i Psi_i");
    iv.write_matrix("I_psi", inv.i_psi, "(3, n_modes)", "sum m_i [x_i]x Psi_i");
    iv.write_matrix("M_ee", inv.m_ee, "(n_modes, n_modes)", "sum m_i Psi_i^T Psi_i");
    std::vector<double> j1;
    for (const auto& a : inv.j1) {
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = a;
      j1.insert(j1.end(), r.data(), r.data() + 9);
    }
    iv.write("J1", std::span<const double>(j1), {static_cast<std::uint64_t>(n_m), 3, 3}, "(n_modes, 3, 3)",
             "sum m_i ([x_i]x^T [Psi_ik]x + [Psi_ik]x^T [x_i]x) per mode k: the inertia tensor's first-order "
             "change in the modal coordinates");
    std::vector<double> j2;
    for (const auto& a : inv.j2) {
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = a;
      j2.insert(j2.end(), r.data(), r.data() + 9);
    }
    iv.write("J2", std::span<const double>(j2),
             {static_cast<std::uint64_t>(n_m), static_cast<std::uint64_t>(n_m), 3, 3}, "(n_modes, n_modes, 3, 3)",
             "sum m_i [Psi_ik]x^T [Psi_il]x per mode pair (k, l): the inertia tensor's second-order change");
    std::vector<double> g;
    for (const auto& a : inv.g) {
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = a;
      g.insert(g.end(), r.data(), r.data() + r.size());
    }
    iv.write("G", std::span<const double>(g), {static_cast<std::uint64_t>(n_m), 3, static_cast<std::uint64_t>(n_m)},
             "(n_modes, 3, n_modes)", "G_k = sum m_i [psi_ik]x Psi_i");

    io::h5::Group tables = root.create_group("tables");
    const FrequencyTable table = frequency_table(modes);
    std::vector<std::string> sets;
    std::vector<std::int64_t> numbers;
    Vector hz(static_cast<Index>(table.size()));
    for (std::size_t r = 0; r < table.size(); ++r) {
      sets.push_back(table[r].set);
      numbers.push_back(table[r].mode);
      hz[static_cast<Index>(r)] = table[r].frequency_hz;
    }
    tables.write_strings("set", sets);
    tables.write("mode", std::span<const std::int64_t>(numbers), {numbers.size()}, "(n_rows,)");
    tables.write_vector("frequency_hz", hz, "(n_rows,)", "[Hz]");
  });
  if (view) write_vtkhdf(outputs.add(view_path(path)), model, modes);
}

std::filesystem::path view_path(const std::filesystem::path& modes_path) {
  std::filesystem::path vtkhdf = modes_path;
  vtkhdf.replace_extension(".vtkhdf");
  return vtkhdf;
}

void write_modes_file(const std::filesystem::path& path, const mesh::FeModel& model, const ModeSet& modes,
                      const Invariants& inv, const io::Provenance& provenance, bool view) {
  io::OutputSet outputs;
  write_modes_file(outputs, path, model, modes, inv, provenance, view);
  outputs.commit();
}

namespace {

/// What a multibody model trusts in a mode set, checked once on read: finite values,
/// non-negative modal stiffness and nodal masses, symmetric mass blocks, the mode count
/// attribute agreeing with the arrays. Each failure names the file and the dataset.
void validate(const ModesFile& m, const std::filesystem::path& path, std::int64_t n_modes_attribute) {
  const std::string f = path.string();
  const Index n = m.omega2.size();
  if (n_modes_attribute != n)
    throw input_error("{}: attribute n_modes = {} but /modes/omega2 has {} entries", f, n_modes_attribute, n);
  auto finite = [&](const auto& a, const char* what) { check_finite(a, f, what); };
  finite(m.nodes, "/nodes");
  finite(m.node_mass, "/node_mass");
  finite(m.psi_masters, "/masters/psi");
  finite(m.master_positions, "/masters/positions");
  for (Index k = 0; k < m.modal_damping.size(); ++k)
    if (!(m.modal_damping[k] >= 0.0 && m.modal_damping[k] <= 1.0))
      throw input_error("{}: /modes/modal_damping of mode {} is {}; expected a damping ratio from 0 to 1", f, k + 1,
                        m.modal_damping[k]);
  check_modal_stiffness(m.omega2, f, "/modes/omega2");
  check_invariants(m.invariants, f,
                   {"/invariants mass", "/invariants/first_moment", "/invariants/inertia", "/invariants/S_psi",
                    "/invariants/I_psi", "/invariants/M_ee", "/invariants/J1", "/invariants/J2", "/invariants/G"});
  if (m.node_mass.size() > 0 && m.node_mass.minCoeff() < 0.0)
    throw input_error("{}: /node_mass has a negative entry ({}); expected nodal masses >= 0", f,
                      m.node_mass.minCoeff());
}

}  // namespace

ModesFile read_modes_file(const std::filesystem::path& path) {
  const io::h5::File file = io::h5::File::open(path);
  const io::h5::Group root = file.root();
  io::check_schema(root, k_modes_schema, k_modes_schema_version);
  ModesFile out;
  out.part_name = root.string_attribute("part");
  out.nodes = root.read_matrix("nodes", -1, 3).transpose();
  out.node_mass = root.read_vector("node_mass", out.nodes.cols());
  const io::h5::Group ms = root.open_group("modes");
  out.omega2 = ms.read_vector("omega2");
  const Index n_m = out.omega2.size();
  out.modal_damping = ms.read_vector("modal_damping", n_m);
  const io::h5::Group masters = root.open_group("masters");
  out.interface_names = masters.read_strings("names");
  out.master_positions =
      masters.read_matrix("positions", static_cast<Index>(out.interface_names.size()), 3).transpose();
  out.psi_masters = masters.read_matrix("psi", 6 * static_cast<Index>(out.interface_names.size()), n_m);
  const io::h5::Group iv = root.open_group("invariants");
  out.invariants.mass = iv.double_attribute("mass");
  out.invariants.first_moment = iv.read_vector("first_moment", 3);
  out.invariants.inertia = iv.read_matrix("inertia", 3, 3);
  out.invariants.s_psi = iv.read_matrix("S_psi", 3, n_m);
  out.invariants.i_psi = iv.read_matrix("I_psi", 3, n_m);
  out.invariants.m_ee = iv.read_matrix("M_ee", n_m, n_m);
  {
    // C-order (n_m, 3, 3), (n_m, n_m, 3, 3) and (n_m, 3, n_m) arrays.
    std::vector<std::uint64_t> dims;
    const auto j1 = iv.read_doubles("J1", &dims);
    const auto j2 = iv.read_doubles("J2");
    const auto g = iv.read_doubles("G");
    const std::size_t m = static_cast<std::size_t>(n_m);
    if (j1.size() != 9 * m || j2.size() != 9 * m * m || g.size() != 3 * m * m)
      throw input_error("{}: /invariants J1, J2 or G has the wrong size for {} modes", path.string(), n_m);
    using Row3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
    for (std::size_t k = 0; k < m; ++k) out.invariants.j1.push_back(Eigen::Map<const Row3>(j1.data() + 9 * k));
    for (std::size_t k = 0; k < m * m; ++k) out.invariants.j2.push_back(Eigen::Map<const Row3>(j2.data() + 9 * k));
    using RowX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    for (std::size_t k = 0; k < m; ++k)
      out.invariants.g.push_back(Eigen::Map<const RowX>(g.data() + 3 * m * k, 3, n_m));
  }
  const io::h5::Group tables = root.open_group("tables");
  const auto sets = tables.read_strings("set");
  const auto numbers = tables.read_ints("mode");
  const Vector hz = tables.read_vector("frequency_hz", static_cast<Index>(sets.size()));
  if (numbers.size() != sets.size()) throw input_error("{}: /tables columns differ in length", path.string());
  for (std::size_t r = 0; r < sets.size(); ++r)
    out.table.push_back({sets[r], static_cast<int>(numbers[r]), hz[static_cast<Index>(r)]});
  validate(out, path, root.has_attribute("n_modes") ? root.int_attribute("n_modes") : n_m);
  return out;
}

}  // namespace shimmy::reduce
