// shimmy-mesh end to end: a good part file gives a readable fe.h5; every bad input gives a
// message naming the file/line/key, exit code 1 (2 for command-line misuse), and no output.
#include "io/sha256.h"
#include "mesh/fe_model.h"
#include "tests/support/stage_runner.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <array>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>
#include <tuple>

namespace shimmy {
namespace {

using test::good_part;
using test::k_box_stl;
using test::StageRun;
using test::write;

StageRun run_mesh(const std::filesystem::path& dir, const std::string& args) {
  return test::run_stage(SHIMMY_MESH_EXE, dir, args);
}

class MeshStage : public ::testing::Test {
 protected:
  void SetUp() override {
    dir =
        test::fresh_directory(std::string("stage-") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    write(dir / "box.stl", k_box_stl);
  }
  /// Runs on a part file with one substitution; expects failure with all `needles` in stderr.
  void expect_failure(const std::string& part, const std::vector<std::string>& needles, int code = 1) {
    write(dir / "part.toml", part);
    const StageRun r = run_mesh(dir, "part.toml -o result.fe.h5");
    EXPECT_EQ(r.code, code) << r.err;
    for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << "missing '" << n << "' in: " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "result.fe.h5")) << "partial output left behind";
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos)
          << "temporary file left: " << entry.path();
    }
  }
  static std::string replace(std::string s, const std::string& from, const std::string& to) {
    const auto pos = s.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    return s.replace(pos, from.size(), to);
  }
  std::filesystem::path dir;
};

TEST_F(MeshStage, GoodPartWritesAReadableFeFile) {
  write(dir / "part.toml", good_part());
  const StageRun r = run_mesh(dir, "part.toml -o bar.fe.h5");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("mass 0.3144"), std::string::npos) << r.out;  // 7860 * 0.1 * 0.02 * 0.02
  const mesh::FeModel m = mesh::read_fe_file(dir / "bar.fe.h5");
  EXPECT_EQ(m.part_name, "bar");
  EXPECT_NEAR(m.mass.mass, 7860.0 * 0.1 * 0.02 * 0.02, 1e-10);
  EXPECT_NEAR(m.mass.center_of_mass[0], 0.05, 1e-12);
  EXPECT_EQ(m.interfaces.size(), 2u);
  EXPECT_EQ(m.coupling.boundary.size(), 9u);
  EXPECT_EQ(m.coupling.boundary_labels.front(), "root:ux");
  EXPECT_EQ(m.matrices.stiffness.rows(), 3 * m.mesh.n_nodes());
  // The coupling read back is the one its mesh and interfaces build, uncoupled-DOF list
  // included (shimmy-reduce partitions and orders K by it).
  const mesh::CouplingTransform built = mesh::build_coupling(m.mesh, m.interfaces);
  EXPECT_FALSE(m.coupling.free_fe_dofs.empty());
  EXPECT_EQ(m.coupling.free_fe_dofs, built.free_fe_dofs);
  EXPECT_EQ(m.coupling.master_offset, built.master_offset);
  EXPECT_EQ(m.coupling.boundary, built.boundary);
  EXPECT_EQ((m.coupling.T - built.T).norm(), 0.0);
  // Provenance: the part file and the geometry with their hashes.
  const auto file = io::h5::File::open(dir / "bar.fe.h5");
  const auto inputs = io::read_inputs(file.root());
  ASSERT_EQ(inputs.size(), 2u);
  EXPECT_EQ(inputs[1].sha256, io::sha256_file(dir / "box.stl"));
}

TEST_F(MeshStage, CommandLineConventions) {
  EXPECT_EQ(run_mesh(dir, "--help").code, 0);
  const StageRun version = run_mesh(dir, "--version");
  EXPECT_EQ(version.code, 0);
  // The revision is the source tree's commit at the build, not at the last configure
  // (cmake/GitRevision.cmake); "-dirty" aside, which an edit since the build changes. A
  // binary built before the last commit fails here, as it should: rebuild, then test.
  if (test::run(fmt::format("git -C '{}' rev-parse --short=12 HEAD > '{}' 2> /dev/null", SHIMMY_SOURCE_DIR,
                            (dir / "head.txt").string())) == 0) {
    std::ifstream in(dir / "head.txt");
    std::string head;
    std::getline(in, head);
    if (!head.empty()) {
      EXPECT_NE(version.out.find(head), std::string::npos) << version.out;
    }
  }
  EXPECT_EQ(run_mesh(dir, "--no-such-option part.toml").code, 2);
  EXPECT_EQ(run_mesh(dir, "").code, 2);  // the part file is required
}

TEST_F(MeshStage, UnknownKeyNamesFileLineAndKey) {
  expect_failure(replace(good_part(), "size = 8.0", "size = 8.0\nsise = 3.0"),
                 {"part.toml:14: unknown key 'mesh.sise'"});
}

TEST_F(MeshStage, ADofListedTwiceOrUnknownIsNamedWithItsKey) {
  // ["ux", "ux"] was taken as ["ux"]: a slip for another DOF, refused.
  expect_failure(replace(good_part(), "dofs = [\"ux\", \"uy\", \"uz\"]", "dofs = [\"ux\", \"ux\", \"uz\"]"),
                 {"interfaces.tip.dofs", "DOF 'ux' is listed twice"});
  expect_failure(replace(good_part(), "dofs = [\"ux\", \"uy\", \"uz\"]", "dofs = [\"ux\", \"uw\"]"),
                 {"interfaces.tip.dofs", "unknown DOF 'uw'"});
}

TEST_F(MeshStage, AMisspeltRequiredKeyIsNamedWithTheKeyItMeant) {
  expect_failure(replace(good_part(), "size = 8.0", "sise = 8.0"),
                 {"part.toml:13: unknown key 'mesh.sise': did you mean 'mesh.size'?"});
}

TEST_F(MeshStage, MassRuleKeysTakeOnlyTheirRules) {
  expect_failure(replace(good_part(), "size = 8.0", "size = 8.0\nc3d20r_mass_points = 10"),
                 {"key 'mesh.c3d20r_mass_points'", "expected 27 (3x3x3, positive definite) or 8"});
  expect_failure(replace(good_part(), "size = 8.0", "size = 8.0\ntet10_mass_points = 5"),
                 {"key 'mesh.tet10_mass_points'", "expected 14 (exact) or 4"});
}

TEST_F(MeshStage, NanAndOutOfRangeParameters) {
  expect_failure(replace(good_part(), "nu = 0.226", "nu = nan"),
                 {"part.toml:9: key 'material.nu': expected a finite number"});
  expect_failure(replace(good_part(), "nu = 0.226", "nu = 0.5"), {"key 'material.nu'", "out of range"});
  expect_failure(replace(good_part(), "E = 2.0e11", "E = -1.0"), {"part.toml:8: key 'material.E'", "out of range"});
  expect_failure(replace(good_part(), "unit = \"mm\"", "unit = \"furlong\""), {"unknown length unit 'furlong'"});
  // Gmsh ignored a min_size above size without a word; a bound is shown as written.
  expect_failure(replace(good_part(), "size = 8.0", "size = 8.0\nmin_size = 20.0"),
                 {"key 'mesh.min_size': min_size = 20 is larger than size = 8"});
  expect_failure(replace(good_part(), "nu = 0.226", "nu = 0.4999999999"), {"value 0.4999999999 is out of range"});
}

TEST_F(MeshStage, NamesThatCannotBeFileOrGroupNamesAndMaterialsBeyondAnyAreRefused) {
  // The part's name is its outputs' default file name: "../escaped" wrote outside the
  // folder, "" a hidden ".fe.h5". An interface "a:b" crashed with an internal error, "a/b"
  // failed only after meshing, in the HDF5 writer.
  expect_failure(replace(good_part(), "name = \"bar\"", "name = \"../escaped\""),
                 {"part.toml:1: key 'name': part name '../escaped': expected a name of letters"});
  expect_failure(replace(good_part(), "name = \"bar\"", "name = \"\""), {"part name '': expected a name"});
  expect_failure(replace(replace(good_part(), "[interfaces.tip]", "[interfaces.\"a:b\"]"), "[interfaces.tip.select]",
                         "[interfaces.\"a:b\".select]"),
                 {"part.toml:", "interface name 'a:b': expected a name of letters"});
  expect_failure(replace(replace(good_part(), "[interfaces.tip]", "[interfaces.\"a/b\"]"), "[interfaces.tip.select]",
                         "[interfaces.\"a/b\".select]"),
                 {"interface name 'a/b'"});
  // A modulus of 2e160 Pa overflowed the stiffness into a 0 Hz first mode with exit 0.
  expect_failure(replace(good_part(), "E = 2.0e11", "E = 2.0e160"),
                 {"key 'material.E': E = 2e+160: expected a Young's modulus > 0 and at most 1e+13 Pa"});
  expect_failure(replace(good_part(), "rho = 7860.0", "rho = 1e9"), {"key 'material.rho'", "at most 100000 kg/m^3"});
  // Without a name, the file's stem, which must be a name too.
  write(dir / "bar.toml", replace(good_part(), "name = \"bar\"\n", ""));
  const StageRun stem = run_mesh(dir, "bar.toml -q");
  EXPECT_EQ(stem.code, 0) << stem.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "bar.fe.h5"));
}

/// An ASCII STL box from `lo` to `hi` [mm], its triangles facing out (or, `inward`, in).
std::string box_facets(const std::array<double, 3>& lo, const std::array<double, 3>& hi, bool inward) {
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  auto corner = [&](int i) {
    return fmt::format("{} {} {}", (i & 1) ? hi[0] : lo[0], ((i >> 1) & 1) ? hi[1] : lo[1],
                       ((i >> 2) & 1) ? hi[2] : lo[2]);
  };
  std::string out;
  for (const auto& q : quads)
    for (const std::array<int, 3> t : {std::array{q[0], q[1], q[2]}, std::array{q[0], q[2], q[3]}})
      out += fmt::format(
          " facet normal 0 0 0\n  outer loop\n   vertex {}\n   vertex {}\n   vertex {}\n  endloop\n endfacet\n",
          corner(t[0]), corner(inward ? t[2] : t[1]), corner(inward ? t[1] : t[2]));
  return out;
}

TEST_F(MeshStage, ASolidInsideASolidIsRefusedAndACavityMeshed) {
  // A second box inside the bar, oriented as the bar: Gmsh meshed it as a cavity, and the
  // part came out hollow (its surface enclosing the sum of both volumes) with exit 0.
  const std::string outer = box_facets({0, 0, 0}, {100, 20, 20}, false);
  write(dir / "nested.stl", "solid nested\n" + outer + box_facets({20, 5, 5}, {80, 15, 15}, false) + "endsolid\n");
  expect_failure(good_part("nested.stl"), {"nested.stl", "2 shells, and shell 2 (12 triangles", "a second solid"});
  // The same inner box facing into it is a cavity: 0.1 x 0.02 x 0.02 - 0.06 x 0.01 x 0.01 m^3 of steel.
  write(dir / "hollow.stl", "solid hollow\n" + outer + box_facets({20, 5, 5}, {80, 15, 15}, true) + "endsolid\n");
  write(dir / "part.toml", good_part("hollow.stl"));
  const StageRun r = run_mesh(dir, "part.toml -o hollow.fe.h5");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(fmt::format("mass {:.6g} kg", 7860.0 * (4e-5 - 6e-6))), std::string::npos) << r.out;
}

TEST_F(MeshStage, AMeshSizeThatWouldExhaustMemoryIsRefusedBeforeMeshing) {
  // 1e-6 mm over the 100 x 20 x 20 mm box: about 3e20 tetrahedra. Gmsh allocated until
  // std::bad_alloc inside its OpenMP region ended the process (SIGABRT).
  expect_failure(replace(good_part(), "size = 8.0", "size = 1e-6"),
                 {"box.stl", "about 3.39e+23 tetrahedra", "limit of 2000000 (mesh.max_elements)"});
  // The limit is the part file's: 1 mm (about 3.4e5 tetrahedra) under a limit of 1e5.
  expect_failure(replace(good_part(), "size = 8.0", "size = 1.0\nmax_elements = 100000"),
                 {"about 3.39e+05 tetrahedra", "limit of 100000"});
  expect_failure(replace(good_part(), "size = 8.0", "size = 8.0\nmax_elements = 0"), {"key 'mesh.max_elements'"});
}

TEST_F(MeshStage, MissingUnreadableAndOpenGeometry) {
  expect_failure(good_part("nothere.stl"), {"part.toml:3: key 'geometry.file'", "does not exist"});
  // A named pipe had been "does not exist".
  ASSERT_EQ(mkfifo((dir / "pipe.stl").c_str(), 0600), 0);
  expect_failure(good_part("pipe.stl"), {"key 'geometry.file'", "is a FIFO (named pipe), not a regular file"});
  write(dir / "junk.stl", "garbage\x01\x02\x03 not a mesh");
  expect_failure(good_part("junk.stl"), {"junk.stl", "cannot read surface mesh"});
  std::string open(k_box_stl);
  const auto first = open.find(" facet");
  open.erase(first, open.find(" facet", first + 1) - first);  // drop one facet
  write(dir / "open.stl", open);
  expect_failure(good_part("open.stl"), {"open.stl", "not a closed", "open edges"});
  // The checks above are specific: the good part in the same directory still meshes.
  write(dir / "part.toml", good_part());
  EXPECT_EQ(run_mesh(dir, "part.toml -o result.fe.h5").code, 0);
}

TEST_F(MeshStage, ANonFiniteOrFarVertexIsRefusedBeforeMeshing) {
  // A NaN vertex welded with every other and a smaller solid was meshed (exit 0); a vertex
  // at 1e200 mm made the enclosed volume NaN, which passed the element-count guard, and
  // Gmsh ran for more than ten minutes.
  for (const auto& [name, coordinate, shown] :
       {std::tuple{"nan.stl", "nan", "(nan, 0, 0) m"}, std::tuple{"far.stl", "1e200", "m: expected finite"},
        std::tuple{"outside.stl", "2e7", "(20000, 0, 0) m"}}) {
    SCOPED_TRACE(name);
    write(dir / name, replace(k_box_stl, "vertex 0 0 0", fmt::format("vertex {} 0 0", coordinate)));
    expect_failure(good_part(name), {name, "vertex 1 of mesh 1", shown, "within 10000 m of the origin"});
  }
}

TEST_F(MeshStage, InvertedElementInAVolumeMesh) {
  write(dir / "inverted.inp",
        "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n*ELEMENT, TYPE=C3D4, ELSET=E\n7, 1, 3, 2, 4\n");
  std::string part = replace(good_part("inverted.inp"), "[mesh]\nsize = 8.0\n", "");
  part = part.substr(0, part.find("[interfaces.root]"));
  expect_failure(part, {"inverted.inp", "element 7", "inverted"});
}

TEST_F(MeshStage, DecksWithAFarNodeOrATwiceDefinedElementAreRefused) {
  // Accepted before with exit code 0: a node at 1e308 (mass "nan kg" in a written fe.h5),
  // and an element label given twice (the element's mass and stiffness counted twice).
  const std::string nodes = "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n5, 1, 1, 1\n";
  std::string part = replace(good_part("deck.inp"), "[mesh]\nsize = 8.0\n", "");
  part = part.substr(0, part.find("[interfaces.root]"));
  write(dir / "deck.inp", nodes + "6, 1e308, 1e308, 1e308\n*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n2, 2, 3, 4, 6\n");
  expect_failure(part, {"deck.inp", "node 6", "expected finite coordinates below 10000 m"});
  write(dir / "deck.inp", nodes + "*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n*ELEMENT, TYPE=C3D4\n1, 2, 3, 4, 5\n");
  expect_failure(part, {"deck.inp:10", "element 1 defined twice (first on line 8)"});
  // A hexahedron collapsed into a wedge (corners 3 = 4 and 7 = 8): quality 0, refused.
  write(dir / "deck.inp", nodes + "6, 1, 0, 1\n7, 1, 1, 1\n*ELEMENT, TYPE=C3D8\n9, 1, 2, 3, 3, 4, 6, 7, 7\n");
  expect_failure(part, {"deck.inp", "element 9 (hex8) lists node 3 twice", "collapsed"});
  // A hexahedron folded at a corner: det J is positive at its 2 x 2 x 2 integration points
  // (so it passed, with a wrong mass) and negative at the corner.
  write(dir / "deck.inp",
        "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 1, 1, 0\n4, 0, 1, 0\n5, 0, 0, 1\n6, 1, 0, 1\n7, 0.55, 0.55, 0.55\n8, 0, 1, "
        "1\n*ELEMENT, TYPE=C3D8\n1, 1, 2, 3, 4, 5, 6, 7, 8\n");
  expect_failure(part, {"deck.inp", "element 1 (hex8) is twisted or inverted at its node 7"});
  // The same element under two labels, or two elements under one tag in a .msh file (Gmsh
  // kept one): the mass changed with exit 0.
  write(dir / "deck.inp", nodes + "*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n2, 2, 3, 4, 5\n3, 2, 4, 3, 1\n");
  expect_failure(part, {"deck.inp", "elements 1 and 3 (tet4) have the same nodes"});
  write(dir / "twice.msh",
        "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n5\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 1 1 1\n$EndNodes\n"
        "$Elements\n2\n1 4 2 1 1 1 2 3 4\n1 4 2 1 1 2 3 4 5\n$EndElements\n");
  expect_failure(replace(part, "deck.inp", "twice.msh"), {"twice.msh", "element 1 is defined twice in $Elements"});
  // Unchanged without the damage; the deck's material and boundary cards are said to go
  // unused (they were dropped without a word).
  write(dir / "deck.inp",
        nodes +
            "*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n2, 2, 3, 4, 5\n*MATERIAL, NAME=AL\n*ELASTIC\n70000., "
            "0.33\n*DENSITY\n2.7e-9\n*BOUNDARY\n1, 1, 6\n");
  write(dir / "part.toml", part);
  const StageRun good = run_mesh(dir, "part.toml -o deck.fe.h5");
  EXPECT_EQ(good.code, 0) << good.err;
  // No interfaces: meshed, with a warning that shimmy-reduce will need one.
  EXPECT_NE(good.err.find("warning: part.toml: no [interfaces]: the part is meshed, but shimmy-reduce needs"),
            std::string::npos)
      << good.err;
  EXPECT_NE(good.err.find("the deck's *ELASTIC / *DENSITY (E = 70000, nu = 0.33, rho = 2.7e-09, in the deck's units) "
                          "are not used"),
            std::string::npos)
      << good.err;
  EXPECT_NE(good.err.find("the deck's 1 *BOUNDARY line is not used"), std::string::npos) << good.err;
}

TEST_F(MeshStage, AModelFileIsNamedForWhatItIs) {
  // Its name had been refused as a part name ("expected a name of letters ...").
  expect_failure(
      "name = \"castering wheel\"\n[bodies.fork]\nmass = 1.0\n",
      {"part.toml: a model file (it has [bodies], [markers] or [joints]), not a part file", "read by shimmy-assemble"});
}

TEST_F(MeshStage, UnmergedSeamsAndSeparatePiecesAreRefused) {
  // Two tetrahedra on the face (2, 3, 4), in mm; an rbe2 patch on the plane z = 0.
  const std::string corners = "*NODE\n1, 0, 0, 0\n2, 10, 0, 0\n3, 0, 10, 0\n4, 0, 0, 10\n5, 10, 10, 10\n";
  const std::string deck = corners + "*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n2, 2, 3, 4, 5\n";
  const std::string base =
      "name = \"pair\"\n[geometry]\nfile = \"pair.inp\"\nunit = \"mm\"\n[material]\nname = \"steel\"\nE = 2.0e11\n"
      "nu = 0.3\nrho = 7850.0\n[interfaces.base]\nmaster = [15.0, 5.0, 0.0]\ndofs = \"all\"\ncoupling = \"rbe2\"\n"
      "[interfaces.base.select]\nkind = \"box\"\nmin = [-1.0, -1.0, -0.1]\nmax = [31.0, 11.0, 0.1]\n";
  write(dir / "pair.inp", deck);
  write(dir / "part.toml", base);
  const StageRun good = run_mesh(dir, "part.toml -o pair.fe.h5");
  ASSERT_EQ(good.code, 0) << good.err;
  // The pair's mass: tetrahedra of 1000/6 and 2000/6 mm^3.
  EXPECT_NEAR(mesh::read_fe_file(dir / "pair.fe.h5").mass.mass, 7850.0 * 500e-9, 1e-15);
  // The second element on copies of the face's nodes (6, 7, 8 at the places of 2, 3, 4): a
  // seam, across which the elements share no node. A seam through part of a bar's section
  // lowered its first mode by 40 % with exit code 0.
  write(dir / "pair.inp", corners +
                              "6, 10, 0, 0\n7, 0, 10, 0\n8, 0, 0, 10\n*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n"
                              "2, 6, 7, 8, 5\n");
  expect_failure(base, {"pair.inp: nodes", "0 m apart", "(and 2 more such pairs)",
                        "coincident nodes that are not "
                        "merged"});
  // The second tetrahedron 20 mm away: two pieces. The rbe2 patch (z = 0) reaches both and
  // joins them rigidly; an rbe3 patch does not, and then the second piece floats free (the
  // reduction failed on its six extra rigid-body motions, saying only that it found none).
  write(dir / "pair.inp", corners +
                              "6, 20, 0, 0\n7, 30, 0, 0\n8, 20, 10, 0\n9, 20, 0, 10\n*ELEMENT, TYPE=C3D4\n"
                              "1, 1, 2, 3, 4\n2, 6, 7, 8, 9\n");
  const StageRun joined = run_mesh(dir, "part.toml -o joined.fe.h5");
  EXPECT_EQ(joined.code, 0) << joined.err;
  expect_failure(replace(base, "coupling = \"rbe2\"", "coupling = \"rbe3\""),
                 {"pair.inp: the mesh is 2 separate pieces (1, 1 elements)", "node 6 at (0.02, 0, 0) m",
                  "expected one connected solid"});
  // The rbe2 patch touching the second tetrahedron at one node (6): the piece turns about
  // it (it passed, and the reduction failed on the extra rigid-body motions).
  write(dir / "pair.inp", corners +
                              "6, 20, 0, 0\n7, 30, 0, 5\n8, 20, 10, 5\n9, 20, 0, 10\n*ELEMENT, TYPE=C3D4\n"
                              "1, 1, 2, 3, 4\n2, 6, 7, 8, 9\n");
  expect_failure(base, {"pair.inp: the mesh is 2 separate pieces (1, 1 elements)",
                        "nor by an rbe2 interface that holds each (at three or more of its nodes, not on one line)"});
}

TEST_F(MeshStage, SelectionThatMatchesNoNodeAndMasterThatCannotCarryItsDofs) {
  expect_failure(replace(good_part(), "radius = 15.0", "radius = 0.001"),
                 {"part.toml:24: [interfaces.tip]", "interface 'tip'", "matches no"});
  expect_failure(replace(replace(good_part(), "center = [100.0, 10.0, 10.0]", "center = [100.0, 0.0, 0.0]"),
                         "radius = 15.0", "radius = 0.5"),
                 {"interface 'tip'", "cannot carry"});
  // A master 1 km off the 0.1 m bar (a length in metres in a part file in mm): it passed,
  // and the reduction then called K_ii singular in a rotation.
  expect_failure(replace(good_part(), "master = [100.0, 10.0, 10.0]", "master = [1e6, 10.0, 10.0]"),
                 {"[interfaces.tip]", "the master (1000, 0.01, 0.01) m is 999.9 m from the nearest of its",
                  "farther than the part's size (0.1039 m)"});
}

TEST_F(MeshStage, TwoIdenticalRunsWriteIdenticalBytes) {
  // No object times (or anything else of the moment) in the file: the SHA-256 that the
  // next stage records of its input changes only when the input does.
  write(dir / "part.toml", good_part());
  std::filesystem::create_directories(dir / "a");
  std::filesystem::create_directories(dir / "b");
  ASSERT_EQ(run_mesh(dir, "part.toml -o a/bar.fe.h5 -q").code, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // HDF5 object times tick in seconds
  ASSERT_EQ(run_mesh(dir, "part.toml -o b/bar.fe.h5 -q").code, 0);
  auto bytes = [&](const char* sub) {
    std::ifstream in(dir / sub / "bar.fe.h5", std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string a = bytes("a"), b = bytes("b");
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b) << "the two runs' fe.h5 differ";
}

TEST_F(MeshStage, OutputIntoAMissingDirectory) {
  write(dir / "part.toml", good_part());
  const StageRun r = run_mesh(dir, "part.toml -o no/such/dir/bar.fe.h5");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("-o no/such/dir/bar.fe.h5: the output directory 'no/such/dir' does not exist"),
            std::string::npos)
      << r.err;
  // Refused before the work: nothing was meshed (the summary would be on stdout).
  EXPECT_EQ(r.out.find("elements"), std::string::npos) << r.out;
  // A directory that is a file is called so, not missing.
  write(dir / "afile", "text");
  const StageRun f = run_mesh(dir, "part.toml -o afile/bar.fe.h5");
  EXPECT_EQ(f.code, 1);
  EXPECT_NE(f.err.find("-o afile/bar.fe.h5: 'afile' is a file, where the output's directory was expected"),
            std::string::npos)
      << f.err;
}

}  // namespace
}  // namespace shimmy
