// Generates the surface geometry of the example nose gear's flexible parts as binary STL
// files, with Gmsh's OpenCASCADE kernel. The STL files are committed; rerun this program
// (build target `nose_gear_geometry`) only when the geometry changes:
//
//   build/release/data/nose_gear_geometry data/nose_gear/geometry
//
// Part frames: z along the steering (shock-absorber) axis, x rearward, y to the side;
// lengths in millimetres. The parts are sized like a fighter-type nose gear (stroke 10 in).

#include <gmsh.h>

#include <cstdio>
#include <string>
#include <vector>

namespace {

void write_stl(const std::string& path, double size) {
  gmsh::option::setNumber("Mesh.MeshSizeMax", size);
  gmsh::option::setNumber("Mesh.MeshSizeMin", 0.3 * size);
  gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 24);
  gmsh::option::setNumber("Mesh.Binary", 1);
  gmsh::model::mesh::generate(2);
  gmsh::write(path);
}

/// Shock-absorber cylinder: a tube with a closed top (the housing trunnion) and a lug for
/// the upper torque-link hinge.
void cylinder(const std::string& dir) {
  gmsh::model::add("cylinder");
  auto& occ = gmsh::model::occ::addCylinder;
  const int outer = occ(0, 0, 0, 0, 0, 600, 70, -1, 6.283185307179586);
  const int bore = occ(0, 0, -1, 0, 0, 541, 52, -1, 6.283185307179586);
  gmsh::vectorpair tube;
  std::vector<gmsh::vectorpair> map;
  gmsh::model::occ::cut({{3, outer}}, {{3, bore}}, tube, map);
  const int lug = gmsh::model::occ::addBox(55, -30, 40, 70, 60, 60);
  const int hole = occ(105, -31, 70, 0, 62, 0, 12, -1, 6.283185307179586);
  gmsh::vectorpair lug_cut;
  gmsh::model::occ::cut({{3, lug}}, {{3, hole}}, lug_cut, map);
  gmsh::vectorpair fused;
  gmsh::model::occ::fuse(tube, lug_cut, fused, map);
  gmsh::model::occ::synchronize();
  write_stl(dir + "/cylinder.stl", 14.0);
}

/// Piston with an asymmetric half fork: a tube sliding in the cylinder bore whose lower
/// end carries one fork arm on one side and the axle stub.
void piston(const std::string& dir) {
  gmsh::model::add("piston");
  auto& occ = gmsh::model::occ::addCylinder;
  const int rod = occ(0, 0, -420, 0, 0, 720, 50, -1, 6.283185307179586);
  const int inner = occ(0, 0, -380, 0, 0, 700, 34, -1, 6.283185307179586);
  gmsh::vectorpair tube;
  std::vector<gmsh::vectorpair> map;
  gmsh::model::occ::cut({{3, rod}}, {{3, inner}}, tube, map);
  const int arm = gmsh::model::occ::addBox(-40, 40, -560, 80, 40, 170);   // fork arm on +y only
  const int axle = occ(0, -60, -540, 0, 140, 0, 28, -1, 6.283185307179586);  // axle stub through the arm
  const int lug = gmsh::model::occ::addBox(45, -30, -400, 60, 60, 50);    // lower torque-link lug
  gmsh::vectorpair fused;
  gmsh::model::occ::fuse(tube, {{3, arm}, {3, axle}, {3, lug}}, fused, map);
  gmsh::model::occ::synchronize();
  write_stl(dir + "/piston.stl", 12.0);
}

/// Torque link: a flat link with a bore at each end.
void torque_link(const std::string& dir) {
  gmsh::model::add("torque_link");
  const int plate = gmsh::model::occ::addBox(0, -30, -12, 220, 60, 24);
  const int hinge = gmsh::model::occ::addCylinder(20, 0, -13, 0, 0, 26, 11, -1, 6.283185307179586);
  const int apex = gmsh::model::occ::addCylinder(200, 0, -13, 0, 0, 26, 11, -1, 6.283185307179586);
  gmsh::vectorpair out;
  std::vector<gmsh::vectorpair> map;
  gmsh::model::occ::cut({{3, plate}}, {{3, hinge}, {3, apex}}, out, map);
  gmsh::model::occ::synchronize();
  write_stl(dir + "/torque_link.stl", 8.0);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  gmsh::initialize(0, nullptr, false);
  gmsh::option::setNumber("General.Terminal", 0);
  cylinder(dir);
  piston(dir);
  torque_link(dir);
  gmsh::finalize();
  return 0;
}
