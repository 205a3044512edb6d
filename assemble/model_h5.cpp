#include "assemble/model_h5.h"

#include "assemble/model_file.h"
#include "io/atomic_output.h"
#include "io/error.h"

namespace shimmy::assemble {

namespace {
constexpr const char* kSchema = "shimmy.model";
constexpr std::int64_t kVersion = 1;
}  // namespace

void write_model_h5(const std::filesystem::path& path, const Multibody& mb, const std::string& model_text,
                    const Budget& budget, io::Provenance provenance) {
  io::AtomicOutput out(path);
  {
    io::h5::File file = io::h5::File::create(out.temp_path());
    io::h5::Group root = file.root();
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
    io::h5::Group g = root.create_group("budget");
    g.set_attribute("bodies", std::int64_t(budget.bodies));
    g.set_attribute("generalized_coordinates", std::int64_t(budget.generalized));
    g.set_attribute("euler_constraints", std::int64_t(budget.euler_constraints));
    g.set_attribute("joint_constraints", std::int64_t(budget.joint_constraints));
    g.set_attribute("independent_coordinates", std::int64_t(budget.independent));
    g.set_attribute("independent_states", std::int64_t(budget.independent_states));
    file.close();
  }
  out.commit();
}

Model read_model_h5(const std::filesystem::path& path) {
  io::h5::File file = io::h5::File::open(path);
  const io::h5::Group root = file.root();
  io::check_schema(root, kSchema, kVersion);
  const auto text = root.read_strings("model_toml");
  if (text.size() != 1) throw input_error("{}: dataset 'model_toml' must hold one string", path.string());
  return read_model_text(text[0], path.string() + ":model_toml");
}

}  // namespace shimmy::assemble
