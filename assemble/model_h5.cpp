#include "assemble/model_h5.h"

#include "assemble/model_file.h"
#include "io/error.h"
#include "io/provenance.h"
#include "io/sha256.h"
#include "reduce/invariants.h"

namespace shimmy::assemble {

namespace {
constexpr const char* kSchema = "shimmy.model";
constexpr std::int64_t kVersion = 1;

Matrix stack(const std::vector<Matrix3>& v) {
  Matrix m(3 * v.size(), 3);
  for (std::size_t k = 0; k < v.size(); ++k) m.middleRows(3 * k, 3) = v[k];
  return m;
}
std::vector<Matrix3> unstack(const Matrix& m) {
  std::vector<Matrix3> v(m.rows() / 3);
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = m.middleRows(3 * k, 3);
  return v;
}

void write_flexible(io::h5::Group& g, const FlexibleData& d) {
  g.set_attribute("source_file", d.file);
  g.set_attribute("source_sha256", d.sha256);
  g.set_attribute("mass", d.mass);
  g.set_attribute("modal_damping", d.damping_ratio);
  g.write_vector("first_moment", d.first_moment, "(3,)");
  g.write_matrix("inertia", d.inertia, "(3, 3)");
  g.write_matrix("s_psi", d.s_psi, "(3, n_modes)");
  g.write_matrix("i_psi", d.i_psi, "(3, n_modes)");
  g.write_matrix("m_ee", d.m_ee, "(n_modes, n_modes)");
  g.write_matrix("j1", stack(d.j1), "(3 n_modes, 3)", "J1_k stacked");
  g.write_matrix("j2", stack(d.j2), "(3 n_modes^2, 3)", "J2_kl stacked, k major");
  Matrix gs(3 * d.g.size(), d.modes());
  for (std::size_t k = 0; k < d.g.size(); ++k) gs.middleRows(3 * k, 3) = d.g[k];
  g.write_matrix("g", gs, "(3 n_modes, n_modes)", "G_k stacked");
  g.write_vector("omega2", d.omega2, "(n_modes,)", "modal stiffness, rad^2/s^2");
  g.write_strings("interfaces", d.interfaces);
  g.write_matrix("master_positions", d.master_positions, "(3, n_interfaces)");
  g.write_matrix("psi_masters", d.psi_masters, "(6 n_interfaces, n_modes)");
}

/// A body's mode set as model.h5 holds it, checked as a modes file is (reduce/invariants.h):
/// `file` and `group` ("/flexible/<body>") name what a failure is in.
std::shared_ptr<FlexibleData> read_flexible(const io::h5::Group& g, const std::string& file, const std::string& group) {
  auto d = std::make_shared<FlexibleData>();
  d->file = g.string_attribute("source_file");
  d->sha256 = g.string_attribute("source_sha256");
  d->mass = g.double_attribute("mass");
  // The mode set's own damping ratio (model.h5 files written before it was kept: none).
  d->damping_ratio = g.has_attribute("modal_damping") ? g.double_attribute("modal_damping") : 0.0;
  if (!(d->damping_ratio >= 0.0 && d->damping_ratio <= 1.0) && !std::isnan(d->damping_ratio))
    throw input_error("{}: {}/modal_damping = {}; expected a damping ratio from 0 to 1", file, group, d->damping_ratio);
  d->first_moment = g.read_vector("first_moment", 3);
  d->inertia = g.read_matrix("inertia", 3, 3);
  d->s_psi = g.read_matrix("s_psi");
  const Index m = d->s_psi.cols();
  d->i_psi = g.read_matrix("i_psi", 3, m);
  d->m_ee = g.read_matrix("m_ee", m, m);
  d->j1 = unstack(g.read_matrix("j1", 3 * m, 3));
  d->j2 = unstack(g.read_matrix("j2", 3 * m * m, 3));
  const Matrix gs = g.read_matrix("g", 3 * m, m);
  for (Index k = 0; k < m; ++k) d->g.push_back(gs.middleRows(3 * k, 3));
  d->omega2 = g.read_vector("omega2", m);
  d->interfaces = g.read_strings("interfaces");
  d->master_positions = g.read_matrix("master_positions", 3, Index(d->interfaces.size()));
  d->psi_masters = g.read_matrix("psi_masters", 6 * Index(d->interfaces.size()), m);
  const std::string at = group + "/";
  const reduce::Invariants inv{d->mass, d->first_moment, d->inertia, d->s_psi, d->i_psi, d->m_ee, d->j1, d->j2, d->g};
  reduce::check_invariants(inv, file,
                           {at + "mass", at + "first_moment", at + "inertia", at + "s_psi", at + "i_psi", at + "m_ee",
                            at + "j1", at + "j2", at + "g"});
  reduce::check_modal_stiffness(d->omega2, file, at + "omega2");
  auto finite = [&](const auto& a, const char* name) { reduce::check_finite(a, file, at + name); };
  finite(d->master_positions, "master_positions");
  finite(d->psi_masters, "psi_masters");
  d->prepare_inertia_forms();
  return d;
}
}  // namespace

void write_model_h5(const std::filesystem::path& path, const Multibody& mb, const std::string& model_text,
                    const Budget& budget, io::Provenance provenance) {
  io::h5::write_file_atomically(path, [&](io::h5::Group& root) {
    provenance.schema = kSchema;
    provenance.schema_version = kVersion;
    io::write_provenance(root, provenance);
    const Model& m = mb.model();
    root.set_attribute("name", m.name);
    root.write_strings("model_toml", {model_text}, "the model file as read (re-read by shimmy-analyse)");
    std::vector<std::string> units;
    for (const auto& p : m.parameters) units.push_back(p.unit);
    root.write_strings("parameter_names", m.parameter_names());
    root.write_strings("parameter_units", units);
    const auto values = m.parameter_values();
    root.write_vector("parameter_values", Eigen::Map<const Vector>(values.data(), values.size()), "(n_parameters,)",
                      "defaults");
    root.write_strings("state_names", mb.state_names());
    const auto u0 = mb.initial_state();
    root.write_vector("initial_state", Eigen::Map<const Vector>(u0.data(), u0.size()), "(n_states,)",
                      "positions and Euler parameters from the model, zero velocities and multipliers");
    // Modal data copied in (all modes of each set; the model file says which are kept).
    io::h5::Group flex = root.create_group("flexible");
    for (const Body& b : m.bodies) {
      if (!b.flexible) continue;
      const auto full = file_modes_loader(".")(b.name, b.flexible->file);
      io::h5::Group g = flex.create_group(b.name);
      write_flexible(g, *full);
    }
    io::h5::Group g = root.create_group("budget");
    g.set_attribute("bodies", std::int64_t(budget.bodies));
    g.set_attribute("generalized_coordinates", std::int64_t(budget.generalized));
    g.set_attribute("euler_constraints", std::int64_t(budget.euler_constraints));
    g.set_attribute("joint_constraints", std::int64_t(budget.joint_constraints));
    g.set_attribute("independent_coordinates", std::int64_t(budget.independent));
    g.set_attribute("independent_states", std::int64_t(budget.independent_states));
  });
}

Model read_model_h5(const std::filesystem::path& path) {
  io::h5::File file = io::h5::File::open(path);
  const io::h5::Group root = file.root();
  io::check_schema(root, kSchema, kVersion);
  const auto text = root.read_strings("model_toml");
  if (text.size() != 1) throw input_error("{}: dataset 'model_toml' must hold one string", path.string());
  // The model is re-read from its text: the text must be the model file the provenance
  // hashed (shimmy-assemble records it first), or an edit of the text would change every
  // result with nothing to show for it.
  if (root.has_attribute("inputs")) {
    const auto inputs = io::read_inputs(root);
    if (!inputs.empty() && inputs.front().sha256 != io::sha256_bytes(text[0]))
      throw input_error(
          "{}: dataset 'model_toml' is not the model file {} it was assembled from (its SHA-256 differs from the "
          "one recorded in 'inputs'): the file was changed after shimmy-assemble wrote it (assemble the model again)",
          path.string(), inputs.front().path.string());
  }
  ModesLoader loader = [&root, &path](const std::string& body, const std::string&) {
    if (!root.contains("flexible") || !root.open_group("flexible").contains(body))
      throw input_error("{}: no modal data for flexible body '{}'", path.string(), body);
    return read_flexible(root.open_group("flexible").open_group(body), path.string(), "/flexible/" + body);
  };
  return read_model_text(text[0], path.string() + ":model_toml", loader);
}

}  // namespace shimmy::assemble
