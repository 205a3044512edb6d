// Generates the surface geometry of the example nose gear's flexible parts as binary STL
// files, with Gmsh's OpenCASCADE kernel, from the dimensions in one parameter file
// (dimensions.toml beside the STL files). The STL files are committed; rerun this program
// (build target `nose_gear_geometry`) only when the dimensions change:
//
//   build/release/data/nose_gear_geometry data/nose_gear/geometry/dimensions.toml
//
// It writes cylinder.stl, piston.stl, piston_rake15.stl and torque_link.stl into the
// folder of the parameter file. Part frames: z along the steering (shock-absorber) axis,
// x rearward, y to the side; lengths in millimetres.

#include "io/error.h"
#include "io/toml_reader.h"

#include <gmsh.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace {

constexpr double kTwoPi = 6.283185307179586;

void write_stl(const std::string& path, double size) {
  gmsh::option::setNumber("Mesh.MeshSizeMax", size);
  gmsh::option::setNumber("Mesh.MeshSizeMin", 0.3 * size);
  gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 24);
  gmsh::option::setNumber("Mesh.Binary", 1);
  gmsh::model::mesh::generate(2);
  gmsh::write(path);
  std::printf("wrote %s\n", path.c_str());
}

/// Shock-absorber cylinder: a tube with a closed top (the housing trunnion) and a lug for
/// the upper torque-link hinge.
void cylinder(shimmy::io::TomlTable t, const std::string& dir) {
  const double ro = t.number("outer_radius", 1, 1e4), rb = t.number("bore_radius", 1, ro - 1);
  const double length = t.number("length", 1, 1e5), depth = t.number("bore_depth", 1, length - 1);
  const auto lug_min = t.vector3("lug_min"), lug_size = t.vector3("lug_size");
  const auto hinge = t.numbers("hinge");
  const double rh = t.number("hinge_radius", 0.1, 1e3), size = t.number("stl_size", 0.1, 1e3);
  t.finish();
  if (hinge.size() != 2) throw shimmy::input_error("{}: expected [x, z]", t.where("hinge"));
  gmsh::model::add("cylinder");
  auto& cyl = gmsh::model::occ::addCylinder;
  const int outer = cyl(0, 0, 0, 0, 0, length, ro, -1, kTwoPi);
  const int bore = cyl(0, 0, -1, 0, 0, depth + 1, rb, -1, kTwoPi);
  gmsh::vectorpair tube;
  std::vector<gmsh::vectorpair> map;
  gmsh::model::occ::cut({{3, outer}}, {{3, bore}}, tube, map);
  const int lug =
      gmsh::model::occ::addBox(lug_min.x(), lug_min.y(), lug_min.z(), lug_size.x(), lug_size.y(), lug_size.z());
  const int hole = cyl(hinge[0], lug_min.y() - 1, hinge[1], 0, lug_size.y() + 2, 0, rh, -1, kTwoPi);
  gmsh::vectorpair lug_cut;
  gmsh::model::occ::cut({{3, lug}}, {{3, hole}}, lug_cut, map);
  gmsh::vectorpair fused;
  gmsh::model::occ::fuse(tube, lug_cut, fused, map);
  gmsh::model::occ::synchronize();
  write_stl(dir + "/cylinder.stl", size);
}

/// Piston with an asymmetric half fork: a tube sliding in the cylinder bore whose lower
/// end carries one fork arm on one side and the axle stub; `axle_x` moves the stub off the
/// steering axis (rake).
void piston(shimmy::io::TomlTable t, const std::string& path, double axle_x) {
  const double ro = t.number("outer_radius", 1, 1e4), ri = t.number("inner_radius", 0.1, ro - 1);
  const double bottom = t.number("bottom"), top = t.number("top", bottom + 1), inner_bottom = t.number("inner_bottom");
  const auto arm_min = t.vector3("arm_min"), arm_size = t.vector3("arm_size");
  const auto axle = t.numbers("axle"), axle_y = t.numbers("axle_y");
  const double ra = t.number("axle_radius", 0.1, 1e3);
  const auto lug_min = t.vector3("lug_min"), lug_size = t.vector3("lug_size");
  const double size = t.number("stl_size", 0.1, 1e3);
  t.finish();
  if (axle.size() != 2) throw shimmy::input_error("{}: expected [x, z]", t.where("axle"));
  if (axle_y.size() != 2 || axle_y[1] <= axle_y[0])
    throw shimmy::input_error("{}: expected [y_start, y_end] with y_end > y_start", t.where("axle_y"));
  gmsh::model::add("piston");
  auto& cyl = gmsh::model::occ::addCylinder;
  const int rod = cyl(0, 0, bottom, 0, 0, top - bottom, ro, -1, kTwoPi);
  const int inner = cyl(0, 0, inner_bottom, 0, 0, top - inner_bottom + 20, ri, -1, kTwoPi);
  gmsh::vectorpair tube;
  std::vector<gmsh::vectorpair> map;
  gmsh::model::occ::cut({{3, rod}}, {{3, inner}}, tube, map);
  const int arm = gmsh::model::occ::addBox(arm_min.x() + axle_x, arm_min.y(), arm_min.z(), arm_size.x(), arm_size.y(),
                                           arm_size.z());
  const int stub = cyl(axle[0] + axle_x, axle_y[0], axle[1], 0, axle_y[1] - axle_y[0], 0, ra, -1, kTwoPi);
  const int lug =
      gmsh::model::occ::addBox(lug_min.x(), lug_min.y(), lug_min.z(), lug_size.x(), lug_size.y(), lug_size.z());
  gmsh::vectorpair fused;
  gmsh::model::occ::fuse(tube, {{3, arm}, {3, stub}, {3, lug}}, fused, map);
  gmsh::model::occ::synchronize();
  write_stl(path, size);
}

/// Torque link: a flat link with a bore at each end.
void torque_link(shimmy::io::TomlTable t, const std::string& dir) {
  const double length = t.number("length", 1, 1e4), width = t.number("width", 1, 1e4);
  const double thick = t.number("thickness", 1, 1e4), hinge = t.number("hinge_x", 0, length);
  const double apex = t.number("apex_x", hinge, length), rb = t.number("bore_radius", 0.1, width / 2);
  const double size = t.number("stl_size", 0.1, 1e3);
  t.finish();
  gmsh::model::add("torque_link");
  const int plate = gmsh::model::occ::addBox(0, -width / 2, -thick / 2, length, width, thick);
  const int h = gmsh::model::occ::addCylinder(hinge, 0, -thick / 2 - 1, 0, 0, thick + 2, rb, -1, kTwoPi);
  const int a = gmsh::model::occ::addCylinder(apex, 0, -thick / 2 - 1, 0, 0, thick + 2, rb, -1, kTwoPi);
  gmsh::vectorpair out;
  std::vector<gmsh::vectorpair> map;
  gmsh::model::occ::cut({{3, plate}}, {{3, h}, {3, a}}, out, map);
  gmsh::model::occ::synchronize();
  write_stl(dir + "/torque_link.stl", size);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIMENSIONS_TOML (the STL files are written beside it)\n", argv[0]);
    return 2;
  }
  try {
    const std::filesystem::path file = argv[1];
    const std::string dir = file.parent_path().empty() ? "." : file.parent_path().string();
    const toml::table root = shimmy::io::parse_toml_file(file);
    shimmy::io::TomlTable top(root, file.string(), "");
    gmsh::initialize(0, nullptr, false);
    gmsh::option::setNumber("General.Terminal", 0);
    cylinder(top.table("cylinder"), dir);
    shimmy::io::TomlTable rake = top.table("piston_rake15");
    const double rake_x = rake.number("axle_x", -1e3, 1e3);
    rake.finish();
    piston(top.table("piston"), dir + "/piston.stl", 0.0);
    piston(top.table("piston"), dir + "/piston_rake15.stl", rake_x);
    torque_link(top.table("torque_link"), dir);
    top.finish();
    gmsh::finalize();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nose_gear_geometry: %s\n", e.what());
    return 1;
  }
  return 0;
}
