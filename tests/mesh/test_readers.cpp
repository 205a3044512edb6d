// Geometry input: surfaces in several assimp formats, surface checks, Gmsh .msh v2/v4 and
// Abaqus .inp volume meshes, all meshed or read into the same solid.
#include "io/error.h"
#include "mesh/assembly.h"
#include "mesh/gmsh_session.h"
#include "mesh/inp_reader.h"
#include "mesh/msh_check.h"
#include "mesh/surface.h"
#include "mesh/tet_mesher.h"
#include "tests/support/calculix.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gmsh.h>
#include <gtest/gtest.h>

#include <fstream>

namespace shimmy::mesh {
namespace {

constexpr double k_a = 0.4, k_b = 0.2, k_c = 0.1;

TriangleSurface box_surface() { return mesh::box_surface(Vector3(k_a, k_b, k_c)); }

void write_ascii_stl(const TriangleSurface& s, const std::filesystem::path& p, int skip = -1) {
  std::ofstream o(p);
  o << "solid box\n";
  for (Index t = 0; t < s.n_triangles(); ++t) {
    if (t == skip) continue;
    o << " facet normal 0 0 0\n  outer loop\n";
    for (int c = 0; c < 3; ++c) {
      const Vector3 v = s.vertices.col(s.triangles(c, t));
      o << fmt::format("   vertex {} {} {}\n", v[0], v[1], v[2]);
    }
    o << "  endloop\n endfacet\n";
  }
  o << "endsolid box\n";
}

void write_binary_stl(const TriangleSurface& s, const std::filesystem::path& p) {
  std::ofstream o(p, std::ios::binary);
  char header[80] = "shimmy test box";
  o.write(header, 80);
  const auto n = static_cast<std::uint32_t>(s.n_triangles());
  o.write(reinterpret_cast<const char*>(&n), 4);
  for (Index t = 0; t < s.n_triangles(); ++t) {
    float data[12] = {0, 0, 0};
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) data[3 + 3 * c + k] = static_cast<float>(s.vertices(k, s.triangles(c, t)));
    }
    o.write(reinterpret_cast<const char*>(data), sizeof data);
    const std::uint16_t attr = 0;
    o.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

void write_obj(const TriangleSurface& s, const std::filesystem::path& p) {
  std::ofstream o(p);
  for (Index v = 0; v < s.vertices.cols(); ++v)
    o << fmt::format("v {} {} {}\n", s.vertices(0, v), s.vertices(1, v), s.vertices(2, v));
  for (Index t = 0; t < s.n_triangles(); ++t)
    o << fmt::format("f {} {} {}\n", s.triangles(0, t) + 1, s.triangles(1, t) + 1, s.triangles(2, t) + 1);
}

void write_ply(const TriangleSurface& s, const std::filesystem::path& p) {
  std::ofstream o(p);
  o << "ply\nformat ascii 1.0\nelement vertex " << s.vertices.cols() << "\nproperty float x\nproperty float y\n"
    << "property float z\nelement face " << s.n_triangles() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (Index v = 0; v < s.vertices.cols(); ++v)
    o << fmt::format("{} {} {}\n", s.vertices(0, v), s.vertices(1, v), s.vertices(2, v));
  for (Index t = 0; t < s.n_triangles(); ++t)
    o << fmt::format("3 {} {} {}\n", s.triangles(0, t), s.triangles(1, t), s.triangles(2, t));
}

TEST(SurfaceImport, EveryFormatGivesTheSameClosedSolid) {
  const auto dir = test::fresh_directory("surfaces");
  const TriangleSurface box = box_surface();
  write_ascii_stl(box, dir / "ascii.stl");
  write_binary_stl(box, dir / "binary.stl");
  write_obj(box, dir / "box.obj");
  write_ply(box, dir / "box.ply");
  for (const char* name : {"ascii.stl", "binary.stl", "box.obj", "box.ply"}) {
    TriangleSurface s = read_surface(dir / name, 1.0);
    EXPECT_EQ(s.vertices.cols(), 8) << name << ": vertices must be welded";
    EXPECT_EQ(s.n_triangles(), 12) << name;
    const SurfaceReport r = require_closed_surface(s);
    EXPECT_NEAR(r.signed_volume, k_a * k_b * k_c, 1e-7) << name;
  }
  // Millimetre files are scaled.
  TriangleSurface mm = read_surface(dir / "ascii.stl", 1e-3);
  EXPECT_NEAR(check_surface(mm).signed_volume, k_a * k_b * k_c * 1e-9, 1e-16);
}

TEST(SurfaceImport, OpenSurfaceIsRejectedWithTheFirstOpenEdge) {
  const auto dir = test::fresh_directory("open-surface");
  write_ascii_stl(box_surface(), dir / "open.stl", 5);
  TriangleSurface s = read_surface(dir / "open.stl", 1.0);
  try {
    require_closed_surface(s);
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("open.stl"), std::string::npos) << msg;
    EXPECT_NE(msg.find("3 open edges"), std::string::npos) << msg;
    EXPECT_NE(msg.find("one triangle only"), std::string::npos) << msg;
  }
}

TEST(SurfaceImport, MisorientedAndInwardSurfaces) {
  TriangleSurface s = box_surface();
  s.triangles.col(0).tail<2>().reverseInPlace();  // one flipped triangle
  EXPECT_GT(check_surface(s).n_misoriented_edges, 0);
  EXPECT_THROW(require_closed_surface(s), InputError);
  TriangleSurface inward = box_surface();
  inward.triangles.row(1).swap(inward.triangles.row(2));
  EXPECT_LT(check_surface(inward).signed_volume, 0.0);
  const SurfaceReport r = require_closed_surface(inward);  // consistently inward: flipped
  EXPECT_GT(r.signed_volume, 0.0);
  EXPECT_GT(check_surface(inward).signed_volume, 0.0);
}

TEST(SurfaceImport, APartFarFromTheOriginForItsSizeIsRefused) {
  // The readers keep 24 bits of each coordinate: the box (smallest extent k_c) moved so
  // far that its rounding reaches 1e-4 of k_c is refused, naming both; moved a hundred
  // times nearer, it reads to its volume (a 20 mm bar 8 km away had come out 4.6 % light).
  const auto dir = test::fresh_directory("far-surface");
  const double limit = 1e-4 * k_c * std::ldexp(1.0, 24);  // where the rounding is 1e-4 of k_c
  for (const double offset : {2.0 * limit, 0.01 * limit}) {
    TriangleSurface moved = box_surface();
    moved.vertices.colwise() += Vector3(offset, 0.0, 0.0);
    write_ascii_stl(moved, dir / "moved.stl");
    if (offset > limit) {
      try {
        (void)read_surface(dir / "moved.stl", 1.0);
        ADD_FAILURE() << "read at " << offset << " m";
      } catch (const InputError& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("moved.stl: its vertices reach"), std::string::npos) << msg;
        EXPECT_NE(msg.find("single precision"), std::string::npos) << msg;
      }
    } else {
      const TriangleSurface s = read_surface(dir / "moved.stl", 1.0);
      EXPECT_NEAR(check_surface(s).signed_volume, k_a * k_b * k_c, 1e-4 * k_a * k_b * k_c) << offset;
    }
  }
}

TEST(SurfaceImport, UnreadableFileNamesAssimpsReason) {
  const auto dir = test::fresh_directory("garbage");
  { std::ofstream(dir / "junk.stl") << "this is not a mesh\x01\x02"; }
  EXPECT_THROW((void)read_surface(dir / "junk.stl", 1.0), InputError);
  EXPECT_THROW((void)read_surface(dir / "missing.stl", 1.0), InputError);
}

TEST(TetMesher, BoxIsFilledWithPositiveQuadraticTetrahedra) {
  TetMeshOptions o;
  o.size = 0.05;
  for (int order : {1, 2}) {
    o.order = order;
    const VolumeMesh m = tetrahedralize(box_surface(), o);
    ASSERT_EQ(m.blocks.size(), 1u);
    EXPECT_EQ(m.blocks[0].type, order == 2 ? ElementType::tet10 : ElementType::tet4);
    EXPECT_NEAR(mesh_volume(m), k_a * k_b * k_c, 1e-12);
    EXPECT_GT(m.n_elements(), 100);
    const ElementQuality q = element_quality(m);
    EXPECT_GT(q.mean_ratio.minCoeff(), 0.05);
    EXPECT_NEAR(q.jacobian_ratio.minCoeff(), 1.0, 1e-9);  // straight-sided
  }
}

TEST(MshReader, Version2And4GiveTheSameMeshAndPhysicalGroups) {
  const auto dir = test::fresh_directory("msh");
  {
    GmshSession session;
    gmsh::model::add("box");
    gmsh::model::occ::addBox(0, 0, 0, k_a, k_b, k_c);
    gmsh::model::occ::synchronize();
    gmsh::vectorpair faces;
    gmsh::model::getEntities(faces, 2);
    // The x = 0 face as a named physical group.
    for (const auto& [dim, tag] : faces) {
      double x0, y0, z0, x1, y1, z1;
      gmsh::model::getBoundingBox(dim, tag, x0, y0, z0, x1, y1, z1);
      if (std::abs(x1) < 1e-5) gmsh::model::setPhysicalName(2, gmsh::model::addPhysicalGroup(2, {tag}), "root");
    }
    gmsh::model::setPhysicalName(3, gmsh::model::addPhysicalGroup(3, {1}), "solid");
    gmsh::option::setNumber("Mesh.MeshSizeMax", 0.06);
    gmsh::option::setNumber("Mesh.ElementOrder", 2);
    gmsh::option::setNumber("Mesh.SecondOrderLinear", 1);
    gmsh::model::mesh::generate(3);
    gmsh::option::setNumber("Mesh.MshFileVersion", 2.2);
    gmsh::write((dir / "v2.msh").string());
    gmsh::option::setNumber("Mesh.MshFileVersion", 4.1);
    gmsh::write((dir / "v4.msh").string());
  }
  const VolumeMesh v2 = read_msh(dir / "v2.msh");
  const VolumeMesh v4 = read_msh(dir / "v4.msh");
  for (const auto* m : {&v2, &v4}) {
    ASSERT_EQ(m->blocks.size(), 1u);
    EXPECT_EQ(m->blocks[0].type, ElementType::tet10);
    EXPECT_NEAR(mesh_volume(*m), k_a * k_b * k_c, 1e-12);
    ASSERT_EQ(m->node_sets.count("root"), 1u);
    for (Index node : m->node_sets.at("root")) EXPECT_NEAR(m->nodes(0, node), 0.0, 1e-12);
  }
  EXPECT_EQ(v2.n_nodes(), v4.n_nodes());
  EXPECT_EQ(v2.n_elements(), v4.n_elements());
  EXPECT_EQ(v2.node_sets.at("root").size(), v4.node_sets.at("root").size());
  const FeMatrices a = assemble(v2, Material{}, {.progress = false});
  const FeMatrices b = assemble(v4, Material{}, {.progress = false});
  EXPECT_NEAR(a.stiffness.norm(), b.stiffness.norm(), 1e-9 * a.stiffness.norm());
}

/// The lines of a text file, and the file written back from them.
std::vector<std::string> read_lines(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

void write_lines(const std::filesystem::path& path, const std::vector<std::string>& lines) {
  std::ofstream out(path);
  for (const auto& l : lines) out << l << '\n';
}

/// Index of the line after `section` (its header line).
std::size_t after(const std::vector<std::string>& lines, const std::string& section) {
  return static_cast<std::size_t>(std::find(lines.begin(), lines.end(), section) - lines.begin()) + 1;
}

/// The header's field `k` changed by `delta`.
std::string bumped(const std::string& header, std::size_t k, long delta) {
  std::istringstream in(header);
  std::vector<long> f;
  for (long v; in >> v;) f.push_back(v);
  f[k] += delta;
  std::string out;
  for (std::size_t i = 0; i < f.size(); ++i) out += (i ? " " : "") + std::to_string(f[i]);
  return out;
}

TEST(MshReader, DamagedStructureIsRefusedByLineBeforeGmshReadsIt) {
  // Gmsh's reader trusts counts and node references: a $Nodes count one too small or an
  // element naming a missing node crashed it, and an $Elements count one too small dropped
  // the last element silently (5 % of the mass gone, exit code 0).
  const auto dir = test::fresh_directory("msh-damage");
  {
    GmshSession session;
    gmsh::model::add("box");
    gmsh::model::occ::addBox(0, 0, 0, k_a, k_b, k_c);
    gmsh::model::occ::synchronize();
    gmsh::option::setNumber("Mesh.MeshSizeMax", 0.08);
    gmsh::option::setNumber("Mesh.ElementOrder", 2);
    gmsh::model::mesh::generate(3);
    for (const double version : {2.2, 4.0, 4.1}) {
      gmsh::option::setNumber("Mesh.MshFileVersion", version);
      gmsh::write((dir / fmt::format("v{}.msh", version)).string());
    }
    gmsh::option::setNumber("Mesh.Binary", 1);
    gmsh::write((dir / "binary.msh").string());
  }
  for (const char* version : {"2.2", "4", "4.1"}) {
    SCOPED_TRACE(version);
    const auto good = dir / fmt::format("v{}.msh", version);
    const std::vector<std::string> lines = read_lines(good);
    EXPECT_NO_THROW(check_msh_structure(good));
    const bool v2 = std::string(version) == "2.2";
    // The count fields: v2 has one; v4 headers start with the number of entity blocks.
    const std::size_t count_field = v2 ? 0 : 1;
    std::vector<std::pair<std::string, std::vector<std::string>>> damages;
    {
      auto l = lines;
      const auto h = after(l, "$Nodes");
      l[h] = bumped(l[h], count_field, -1);
      damages.emplace_back("nodes count -1", l);
    }
    {
      auto l = lines;
      const auto h = after(l, "$Elements");
      l[h] = bumped(l[h], count_field, -1);
      damages.emplace_back("elements count -1", l);
    }
    {
      auto l = lines;
      const auto h = after(l, "$Elements");
      l[h] = bumped(l[h], count_field, +1);
      damages.emplace_back("elements count +1", l);
    }
    {
      auto l = lines;  // the last element line names a node that does not exist
      const auto end = static_cast<std::size_t>(std::find(l.begin(), l.end(), "$EndElements") - l.begin());
      auto& e = l[end - 1];
      while (!e.empty() && e.back() == ' ') e.pop_back();
      e = e.substr(0, e.rfind(' ')) + " 987654";
      damages.emplace_back("missing node", l);
    }
    {
      auto l = lines;  // truncated inside $Elements
      l.resize(after(l, "$Elements") + 3);
      damages.emplace_back("truncated", l);
    }
    {
      auto l = lines;  // a coordinate that is not a number
      const auto end = static_cast<std::size_t>(std::find(l.begin(), l.end(), "$EndNodes") - l.begin());
      l[end - 1] = v2 ? "5 0.1 nan 0.2" : "0.1 nan 0.2";
      damages.emplace_back("nan", l);
    }
    for (const auto& [what, damaged] : damages) {
      SCOPED_TRACE(what);
      const auto path = dir / "bad.msh";
      write_lines(path, damaged);
      try {
        (void)read_msh(path);
        ADD_FAILURE() << "accepted";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("bad.msh:"), std::string::npos) << e.what();
      }
    }
  }
  try {
    (void)read_msh(dir / "binary.msh");
    ADD_FAILURE() << "a binary file was passed to Gmsh unchecked";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("save it as ASCII"), std::string::npos) << e.what();
  }
}

TEST(InpReader, ElementTypesSetsAndGenerate) {
  const auto dir = test::fresh_directory("inp");
  {
    std::ofstream o(dir / "two.inp");
    o << "** two tetrahedra and a hexahedron sharing nodes\n*HEADING\ntest\n*NODE, NSET=ALL\n"
         "1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n5, 1, 1, 1\n"
         "*ELEMENT, TYPE=C3D4, ELSET=TETS\n1, 1, 2, 3, 4\n2, 2, 3, 4, 5\n"
         "*NSET, NSET=BASE, GENERATE\n1, 3, 1\n*NSET, NSET=TOP\n4,\n5\n*NSET, NSET=BOTH\nBASE, TOP\n";
  }
  const InpDeck deck = read_inp(dir / "two.inp");
  EXPECT_EQ(deck.mesh.n_nodes(), 5);
  EXPECT_EQ(deck.mesh.n_elements(), 2);
  EXPECT_EQ(deck.mesh.node_sets.at("BASE").size(), 3u);
  EXPECT_EQ(deck.mesh.node_sets.at("TOP").size(), 2u);
  EXPECT_EQ(deck.mesh.node_sets.at("BOTH").size(), 5u);
  {
    std::ofstream o(dir / "bad.inp");
    o << "*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n";
  }
  try {
    (void)read_inp(dir / "bad.inp");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.inp:4: node 2 is not defined"), std::string::npos) << e.what();
  }
  {
    std::ofstream o(dir / "shell.inp");
    o << "*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=S4\n1, 1, 1, 1, 1\n";
  }
  EXPECT_THROW((void)read_inp(dir / "shell.inp"), InputError);
}

TEST(InpReader, AsTolerantAsCalculixWhereTheMeaningIsClearWithAWarningEach) {
  const auto dir = test::fresh_directory("inp-lenient");
  {
    std::ofstream o(dir / "lenient.inp");
    // A stray line before the first keyword; an empty and an omitted coordinate; a C3D8
    // line with the 20 labels of a C3D20 (ccx uses the first 8); GENERATE over a gap.
    o << "written by some pre-processor\n*NODE\n"
         "1, 0, 0, 0\n2, 1, 0, 0\n3, 1, 1, 0\n4, 0, 1\n5, 0, , 1\n6, 1, 0, 1\n7, 1, 1, 1\n8, 0, 1, 1\n"
         "10, 5, 5, 5\n"
         "*ELEMENT, TYPE=C3D8\n1, 1, 2, 3, 4, 5, 6, 7, 8, 10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 10\n"
         "*NSET, NSET=Base, GENERATE\n1, 12, 1\n";
  }
  const InpDeck deck = read_inp(dir / "lenient.inp");
  EXPECT_EQ(deck.mesh.n_elements(), 1);
  const auto& block = deck.mesh.blocks.at(0);
  for (int a = 0; a < 8; ++a) EXPECT_EQ(deck.mesh.node_ids[static_cast<std::size_t>(block.connectivity(a, 0))], a + 1);
  // Node 4 (z omitted) and node 5 (y empty) read with 0 there.
  EXPECT_EQ(deck.mesh.nodes(2, 3), 0.0);
  EXPECT_EQ(deck.mesh.nodes(1, 4), 0.0);
  EXPECT_EQ(deck.mesh.nodes(2, 4), 1.0);
  EXPECT_EQ(deck.mesh.node_sets.at("Base").size(), 9u);  // 1..12 over the labels that exist
  const std::string all = fmt::format("{}", fmt::join(deck.warnings, "\n"));
  ASSERT_EQ(deck.warnings.size(), 4u) << all;
  EXPECT_NE(all.find("lenient.inp:1: 1 line before the first keyword ignored"), std::string::npos) << all;
  EXPECT_NE(all.find("lenient.inp:6: 2 empty or missing node coordinates read as 0"), std::string::npos) << all;
  EXPECT_NE(all.find("lenient.inp:13: 1 element line listed more node labels"), std::string::npos) << all;
  EXPECT_NE(all.find("node set 'Base': 3 labels of its GENERATE ranges name no node"), std::string::npos) << all;
  // A plain set naming a node that does not exist is still an error.
  {
    std::ofstream o(dir / "missing.inp");
    o << "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n"
         "*NSET, NSET=S\n1, 9\n";
  }
  EXPECT_THROW((void)read_inp(dir / "missing.inp"), InputError);
}

TEST(InpReader, IncludesStayInTheDecksFolderAndNothingElseIsEchoed) {
  const auto dir = test::fresh_directory("inp-include");
  std::filesystem::create_directories(dir / "deck" / "mesh");
  {
    std::ofstream(dir / "deck" / "mesh" / "nodes.inp") << "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n";
    std::ofstream(dir / "deck" / "part.inp") << "*INCLUDE, INPUT=mesh/nodes.inp\n*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n";
  }
  EXPECT_EQ(read_inp(dir / "deck" / "part.inp").mesh.n_elements(), 1);  // below the deck: fine
  std::ofstream(dir / "secret.txt") << "root:x:0:0:root:/root:/bin/bash\n";
  for (const char* target : {"../secret.txt", "/etc/passwd"}) {
    SCOPED_TRACE(target);
    std::ofstream(dir / "deck" / "escape.inp") << "*INCLUDE, INPUT=" << target << "\n";
    try {
      (void)read_inp(dir / "deck" / "escape.inp");
      ADD_FAILURE() << "followed the include";
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("escape.inp:1: *INCLUDE, INPUT="), std::string::npos) << m;
      EXPECT_NE(m.find("outside the deck's folder"), std::string::npos) << m;
      EXPECT_EQ(m.find("root:"), std::string::npos) << "echoed the file: " << m;
    }
  }
  // A binary file given as a deck: refused, its bytes not echoed.
  {
    std::ofstream o(dir / "deck" / "blob.inp", std::ios::binary);
    o.write("*NODE\n1, 0\x01\x02SECRET\n", 20);
  }
  try {
    (void)read_inp(dir / "deck" / "blob.inp");
    ADD_FAILURE() << "accepted a binary line";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("blob.inp:2: not a text line"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("SECRET"), std::string::npos) << e.what();
  }
}

TEST(InpReader, ConstraintsShimmyCannotExpressAreRefusedNotDropped) {
  const auto dir = test::fresh_directory("inp-tie");
  for (const char* keyword :
       {"*TIE, NAME=T1", "*EQUATION", "*RIGID BODY, NSET=S, REF NODE=1", "*MPC", "*CONTACT PAIR, INTERACTION=I"}) {
    SCOPED_TRACE(keyword);
    {
      std::ofstream o(dir / "tied.inp");
      o << "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n"
        << keyword << "\nS1, S2\n";
    }
    try {
      (void)read_inp(dir / "tied.inp");
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("tied.inp:8:"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("cannot express"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace shimmy::mesh
