#include "mesh/part_spec.h"

#include "io/atomic_output.h"
#include "io/error.h"
#include "io/toml_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <sstream>

namespace shimmy::mesh {
namespace {

std::string lower_extension(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

std::array<bool, 6> parse_dofs(io::TomlTable& t, const std::string& key) {
  std::array<bool, 6> dofs{};
  std::vector<std::string> names;
  // Either a shorthand string or an array of DOF names.
  if (t.is_string(key)) {
    const std::string s = t.string(key);
    if (s == "all") return {true, true, true, true, true, true};
    if (s == "translations") return {true, true, true, false, false, false};
    if (s == "rotations") return {false, false, false, true, true, true};
    names = {s};
  } else {
    names = t.strings(key);
  }
  for (const auto& n : names) {
    const auto it = std::find(k_dof_names.begin(), k_dof_names.end(), n);
    if (it == k_dof_names.end()) {
      throw input_error(
          "{}: unknown DOF '{}' (expected ux, uy, uz, rx, ry, rz, or \"all\", \"translations\", "
          "\"rotations\")",
          t.where(key), n);
    }
    bool& listed = dofs[static_cast<std::size_t>(it - k_dof_names.begin())];
    // Twice is a slip for another DOF (["ux", "ux"] for ["ux", "uy"]), not a request.
    if (listed) throw input_error("{}: DOF '{}' is listed twice (expected each DOF at most once)", t.where(key), n);
    listed = true;
  }
  return dofs;
}

Selection parse_selection(io::TomlTable t, double scale) {
  Selection s;
  const std::string kind = t.choice("kind", {"sphere", "cylinder", "box", "node_set"});
  if (kind == "sphere") {
    s.kind = SelectionKind::sphere;
    s.center = scale * t.vector3("center");
    s.radius = scale * t.number("radius", 0.0);
    if (!(s.radius > 0.0)) throw input_error("{}: radius must be > 0", t.where("radius"));
  } else if (kind == "cylinder") {
    s.kind = SelectionKind::cylinder;
    s.center = scale * t.vector3("point");
    s.axis = t.vector3("axis");
    if (!(s.axis.norm() > 0.0)) throw input_error("{}: axis must be a non-zero vector", t.where("axis"));
    s.axis.normalize();
    s.radius = scale * t.number("radius", 0.0);
    s.tolerance = scale * t.number("tolerance", 0.0);
    if (t.has("axial_range")) {
      const auto range = t.numbers("axial_range");
      if (range.size() != 2 || range[0] > range[1]) {
        throw input_error("{}: expected [min, max] along the axis from 'point'", t.where("axial_range"));
      }
      s.axial_min = scale * range[0];
      s.axial_max = scale * range[1];
    }
  } else if (kind == "box") {
    s.kind = SelectionKind::box;
    s.box_min = scale * t.vector3("min");
    s.box_max = scale * t.vector3("max");
    if ((s.box_min.array() > s.box_max.array()).any()) {
      throw input_error("{}: every component of min must be <= max", t.where("max"));
    }
  } else {
    s.kind = SelectionKind::node_set;
    s.node_set = t.string("name");
  }
  s.surface_only = t.boolean_or("surface_only", s.kind != SelectionKind::node_set);
  t.finish();
  return s;
}

}  // namespace

std::optional<double> length_unit_scale(const std::string& unit) {
  if (unit == "m") return 1.0;
  if (unit == "mm") return 1e-3;
  if (unit == "cm") return 1e-2;
  if (unit == "in") return 0.0254;
  if (unit == "ft") return 0.3048;
  return std::nullopt;
}

PartSpec read_part_spec(const std::filesystem::path& path) {
  const toml::table root_table = io::parse_toml_file(path);
  io::TomlTable root(root_table, path.string(), "");
  // A model file given for a part file: said so (its name had been refused as a part name).
  if (!root_table.contains("geometry") &&
      (root_table.contains("bodies") || root_table.contains("joints") || root_table.contains("markers")))
    throw input_error(
        "{}: a model file (it has [bodies], [markers] or [joints]), not a part file; expected [geometry], "
        "[material] and [interfaces] (docs/part-file.md); a model file is read by shimmy-assemble",
        path.string());
  PartSpec spec;
  spec.file = path;
  spec.name = root.string_or("name", path.stem().string());
  io::check_name(spec.name, root.has("name") ? root.where("name") : path.string(), "part name");

  // [geometry]
  {
    io::TomlTable g = root.table("geometry");
    const std::string file = g.string("file");
    spec.geometry = std::filesystem::path(file).is_absolute() ? std::filesystem::path(file) : path.parent_path() / file;
    spec.length_unit = g.string_or("unit", "m");
    const auto scale = length_unit_scale(spec.length_unit);
    if (!scale)
      throw input_error("{}: unknown length unit '{}' (expected m, mm, cm, in or ft)", g.where("unit"),
                        spec.length_unit);
    spec.length_scale = *scale;
    if (const std::string why = io::not_an_input_file(spec.geometry); !why.empty()) {
      throw input_error("{}: geometry file '{}' {}", g.where("file"), spec.geometry.string(),
                        why == "no such file" ? "does not exist" : (why.rfind("a ", 0) == 0 ? "is " + why : why));
    }
    const std::string ext = lower_extension(spec.geometry);
    spec.kind = ext == ".msh" ? GeometryKind::gmsh_volume
                              : (ext == ".inp" ? GeometryKind::abaqus_volume : GeometryKind::surface);
    g.finish();
  }

  // [material]
  {
    io::TomlTable m = root.table("material");
    spec.material.name = m.string_or("name", "material");
    // Bounded where materials end (diamond, about 1.2e12 Pa; osmium, 22600 kg/m^3): a
    // modulus of 2e160 Pa overflowed the stiffness matrix into wrong frequencies.
    spec.material.youngs_modulus = m.number("E", 0.0);
    if (!(spec.material.youngs_modulus > 0.0 && spec.material.youngs_modulus <= k_max_youngs_modulus))
      throw input_error("{}: E = {:g}: expected a Young's modulus > 0 and at most {:g} Pa", m.where("E"),
                        spec.material.youngs_modulus, k_max_youngs_modulus);
    spec.material.poisson_ratio = m.number("nu", -0.999, 0.4999);
    spec.material.density = m.number("rho", 0.0);
    if (!(spec.material.density > 0.0 && spec.material.density <= k_max_density))
      throw input_error("{}: rho = {:g}: expected a density > 0 and at most {:g} kg/m^3", m.where("rho"),
                        spec.material.density, k_max_density);
    m.finish();
  }

  // [mesh]
  {
    auto maybe = root.optional_table("mesh");
    const bool surface = spec.kind == GeometryKind::surface;
    if (surface && !maybe) {
      throw input_error("{}: missing [mesh] table with 'size' (a surface geometry must be meshed)", root.where());
    }
    if (maybe) {
      io::TomlTable m = *maybe;
      const std::string element = m.choice("element", {"tet10", "tet4"}, std::string("tet10"));
      spec.element = element == "tet4" ? ElementType::tet4 : ElementType::tet10;
      spec.meshing.order = spec.element == ElementType::tet4 ? 1 : 2;
      if (surface) {
        spec.meshing.size = spec.length_scale * m.number("size", 0.0);
        if (!(spec.meshing.size > 0.0)) throw input_error("{}: size must be > 0", m.where("size"));
      } else if (m.has("size")) {
        throw input_error("{}: 'size' applies to surface geometry only; '{}' is already a volume mesh", m.where("size"),
                          spec.geometry.string());
      }
      spec.meshing.min_size = spec.length_scale * m.number_or("min_size", 0.0, 0.0);
      if (surface && spec.meshing.min_size > spec.meshing.size)  // Gmsh ignored it without a word
        throw input_error("{}: min_size = {:g} is larger than size = {:g}; expected at most size", m.where("min_size"),
                          spec.meshing.min_size / spec.length_scale, spec.meshing.size / spec.length_scale);
      spec.meshing.remesh_surface = m.boolean_or("remesh_surface", true);
      spec.meshing.feature_angle = m.number_or("feature_angle", 40.0, 0.0, 180.0);
      spec.meshing.curved = m.boolean_or("curved", false);
      spec.meshing.max_elements = m.integer_or("max_elements", spec.meshing.max_elements, 1, 2'000'000'000);
      const auto mass_points = m.integer_or("tet10_mass_points", 14, 4, 14);
      if (mass_points != 4 && mass_points != 14) {
        throw input_error("{}: expected 14 (exact) or 4 (as CalculiX)", m.where("tet10_mass_points"));
      }
      spec.assembly.tet10_mass_degree = mass_points == 14 ? 5 : 2;
      // C3D20R decks: the mass of the reduced-integration hexahedron with 3x3x3 points
      // (positive definite) or, to reproduce CalculiX to its digits, its 2x2x2.
      const auto hex_points = m.integer_or("c3d20r_mass_points", 27, 8, 27);
      if (hex_points != 8 && hex_points != 27) {
        throw input_error("{}: expected 27 (3x3x3, positive definite) or 8 (2x2x2, as CalculiX)",
                          m.where("c3d20r_mass_points"));
      }
      spec.assembly.hex20r_mass_points = hex_points == 27 ? 3 : 2;
      m.finish();
    }
  }

  // [interfaces.<name>]
  for (auto& [name, table] : root.named_tables("interfaces")) {
    InterfaceSpec itf;
    io::check_name(name, table.where(), "interface name");
    itf.name = name;
    itf.where = table.where();
    itf.master = spec.length_scale * table.vector3("master");
    itf.dofs = parse_dofs(table, "dofs");
    itf.coupling =
        table.choice("coupling", {"rbe2", "rbe3"}, std::string("rbe2")) == "rbe3" ? Coupling::rbe3 : Coupling::rbe2;
    itf.selection = parse_selection(table.table("select"), spec.length_scale);
    table.finish();
    spec.interfaces.push_back(std::move(itf));
  }
  root.finish();

  // Effective options, echoed into the output's provenance.
  std::ostringstream o;
  o << fmt::format("name = \"{}\"\n[geometry]\nfile = \"{}\"\nunit = \"{}\"\n", spec.name, spec.geometry.string(),
                   spec.length_unit);
  o << fmt::format("[material]\nname = \"{}\"\nE = {:.10g}\nnu = {:.10g}\nrho = {:.10g}\n", spec.material.name,
                   spec.material.youngs_modulus, spec.material.poisson_ratio, spec.material.density);
  o << fmt::format(
      "[mesh]\nelement = \"{}\"\nsize_m = {:.10g}\nmin_size_m = {:.10g}\nremesh_surface = {}\n"
      "feature_angle = {}\ncurved = {}\ntet10_mass_points = {}\nc3d20r_mass_points = {}\n",
      element_name(spec.element), spec.meshing.size, spec.meshing.min_size, spec.meshing.remesh_surface,
      spec.meshing.feature_angle, spec.meshing.curved, spec.assembly.tet10_mass_degree == 5 ? 14 : 4,
      spec.assembly.hex20r_mass_points == 3 ? 27 : 8);
  for (const auto& itf : spec.interfaces) {
    std::vector<std::string> dofs;
    for (int c = 0; c < 6; ++c) {
      if (itf.dofs[static_cast<std::size_t>(c)])
        dofs.push_back(std::string("\"") + k_dof_names[static_cast<std::size_t>(c)] + "\"");
    }
    o << fmt::format("[interfaces.{}]\nmaster_m = [{:.10g}, {:.10g}, {:.10g}]\ndofs = [{}]\ncoupling = \"{}\"\n",
                     itf.name, itf.master[0], itf.master[1], itf.master[2], fmt::join(dofs, ", "),
                     itf.coupling == Coupling::rbe3 ? "rbe3" : "rbe2");
  }
  spec.effective_options = o.str();
  return spec;
}

}  // namespace shimmy::mesh
