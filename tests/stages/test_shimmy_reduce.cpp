// shimmy-reduce end to end: modes.h5 and its view from a meshed part, --table / --check,
// and bad inputs (foreign, truncated, no boundary DOFs, too many modes, bad reference).
#include "io/hdf5.h"
#include "reduce/modes_file.h"
#include "tests/support/stage_runner.h"

#include <gtest/gtest.h>

#include <iterator>

#include <fstream>

namespace shimmy {
namespace {

using test::StageRun;

class ReduceStage : public ::testing::Test {
 protected:
  void SetUp() override {
    dir =
        test::fresh_directory(std::string("reduce-") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    test::write(dir / "box.stl", test::k_box_stl);
    test::write(dir / "part.toml", test::good_part());
    ASSERT_EQ(test::run_stage(SHIMMY_MESH_EXE, dir, "part.toml -o bar.fe.h5 -q").code, 0);
  }
  StageRun reduce(const std::string& args) { return test::run_stage(SHIMMY_REDUCE_EXE, dir, args); }
  void expect_failure(const std::string& args, const std::vector<std::string>& needles) {
    std::filesystem::remove(dir / "out.modes.h5");
    const StageRun r = reduce(args + " -o out.modes.h5");
    EXPECT_EQ(r.code, 1) << r.err;
    for (const auto& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << "missing '" << n << "' in: " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.modes.h5"));
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
    }
  }
  std::filesystem::path dir;
};

TEST_F(ReduceStage, WritesModesViewAndTableThatChecksAgainstItself) {
  const StageRun r = reduce("bar.fe.h5 -o bar.modes.h5 --modes 3 --table bar.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(std::filesystem::exists(dir / "bar.modes.vtkhdf"));
  const reduce::ModesFile m = reduce::read_modes_file(dir / "bar.modes.h5");
  EXPECT_EQ(m.omega2.size(), 9 + 3 - 6);
  EXPECT_NEAR(m.invariants.mass, 7860.0 * 0.1 * 0.02 * 0.02, 1e-9);
  EXPECT_EQ(m.interface_names, (std::vector<std::string>{"root", "tip"}));
  const auto table = reduce::read_frequency_table(dir / "bar.csv");
  EXPECT_EQ(table.size(), 3u + 6u);
  EXPECT_EQ(reduce("bar.fe.h5 -o again.modes.h5 --modes 3 --check bar.csv --rtol 1e-9").code, 0);
  // The reference is an input: a --table on it is refused before any work (it had been
  // overwritten with the run's own table, exit 0).
  auto text_of = [](const std::filesystem::path& path) {
    std::ifstream in(path);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string reference = text_of(dir / "bar.csv");
  expect_failure("bar.fe.h5 --modes 3 --check bar.csv --table bar.csv", {"--table bar.csv", "is the input file"});
  EXPECT_EQ(text_of(dir / "bar.csv"), reference);

  // Perturb one reference frequency: --check must fail and name the mode.
  auto perturbed = table;
  perturbed[4].frequency_hz *= 1.001;
  reduce::write_frequency_table(dir / "perturbed.csv", perturbed);
  expect_failure("bar.fe.h5 --modes 3 --check perturbed.csv --rtol 1e-6 --table drift.csv",
                 {"drifted", "reduced_free_free mode 2"});
  // modes.h5, its view and the table are one set: a failed run writes none of them.
  EXPECT_FALSE(std::filesystem::exists(dir / "drift.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.modes.vtkhdf"));
  // A reference with modes the run does not produce.
  auto more = table;
  more.push_back({"fixed_interface", 9, 1.0e5});
  reduce::write_frequency_table(dir / "more.csv", more);
  expect_failure("bar.fe.h5 --modes 3 --check more.csv", {"fixed_interface mode 9: missing"});
  test::write(dir / "broken.csv", "set,mode,frequency_hz\nreduced_free_free,one,12\n");
  expect_failure("bar.fe.h5 --check broken.csv", {"broken.csv:2", "an integer mode and a number frequency_hz"});
  // Read in full: "1.9" was mode 1, a frequency with trailing letters and an extra column
  // were taken.
  for (const char* row : {"reduced_free_free,1.9,12", "reduced_free_free,1,8590.5abc", "reduced_free_free,1,12,x"}) {
    test::write(dir / "broken.csv", std::string("set,mode,frequency_hz\n") + row + "\n");
    expect_failure("bar.fe.h5 --check broken.csv", {"broken.csv:2", "expected"});
  }
}

// The ParaView view opens in VTK's own VTKHDF reader (Debian python3-vtk9) with the mesh
// and one vector field per mode equal to the mode shapes in modes.h5.
TEST_F(ReduceStage, ViewOpensInVtksReaderWithTheModeShapes) {
  const std::string python = SHIMMY_SYSTEM_PYTHON;
  if (test::run(python + " -c 'from vtkmodules.vtkIOHDF import vtkHDFReader; import h5py' 2>/dev/null") != 0) {
    GTEST_SKIP() << "Debian python3-vtk9 / python3-h5py not installed";
  }
  ASSERT_EQ(reduce("bar.fe.h5 -o bar.modes.h5 --modes 2").code, 0);
  test::write(dir / "view.py", R"(
import sys, h5py, numpy as np
from vtkmodules.vtkIOHDF import vtkHDFReader
from vtkmodules.util.numpy_support import vtk_to_numpy
r = vtkHDFReader()
r.SetFileName("bar.modes.vtkhdf")
r.Update()
grid = r.GetOutput()
f = h5py.File("bar.modes.h5", "r")
psi = f["modes/psi"][:]
nodes = f["nodes"][:]
assert grid.GetNumberOfPoints() == nodes.shape[0], grid.GetNumberOfPoints()
assert grid.GetNumberOfCells() > 0 and grid.GetCellType(0) == 24, grid.GetCellType(0)
pd = grid.GetPointData()
assert pd.GetNumberOfArrays() == psi.shape[1], pd.GetNumberOfArrays()
assert np.allclose(vtk_to_numpy(grid.GetPoints().GetData()), nodes)
# By name (mode_01_..., in frequency order): readers list a group's arrays in the file's
# storage order, which is not the order of the names.
names = sorted(pd.GetArrayName(k) for k in range(pd.GetNumberOfArrays()))
for k, name in enumerate(names):
    assert name.startswith(f"mode_{k + 1:02d}_"), name
    a = vtk_to_numpy(pd.GetArray(name))
    assert np.allclose(a.reshape(-1), psi[:, k]), k
print("ok")
)");
  EXPECT_EQ(test::run(fmt::format("cd '{}' && {} view.py", dir.string(), python)), 0);
}

TEST_F(ReduceStage, ForeignTruncatedAndWrongSchemaInputs) {
  test::write(dir / "text.h5", "plain text");
  expect_failure("text.h5", {"text.h5", "not an HDF5 file"});
  std::filesystem::copy_file(dir / "bar.fe.h5", dir / "cut.fe.h5");
  std::filesystem::resize_file(dir / "cut.fe.h5", std::filesystem::file_size(dir / "bar.fe.h5") / 3);
  expect_failure("cut.fe.h5", {"cut.fe.h5"});
  ASSERT_EQ(reduce("bar.fe.h5 -o bar.modes.h5 -q").code, 0);
  expect_failure("bar.modes.h5", {"has schema 'shimmy.modes', expected 'shimmy.fe'"});
}

TEST_F(ReduceStage, AnOutputThatIsItsOwnInputIsRefusedAndTheInputKept) {
  // The output's rename would have replaced the fe.h5 it was made from, under its own name
  // or another (a hard link), with exit code 0.
  std::filesystem::copy_file(dir / "bar.fe.h5", dir / "same.fe.h5");
  std::filesystem::create_hard_link(dir / "same.fe.h5", dir / "alias.h5");
  const auto bytes = std::filesystem::file_size(dir / "same.fe.h5");
  for (const char* out : {"same.fe.h5", "./same.fe.h5", "alias.h5"}) {
    const StageRun r = reduce(fmt::format("same.fe.h5 -o {} -q", out));
    EXPECT_EQ(r.code, 1) << out << ": " << r.err;
    EXPECT_NE(r.err.find("is the input file"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("same.fe.h5"), std::string::npos) << r.err;
    EXPECT_EQ(std::filesystem::file_size(dir / "same.fe.h5"), bytes);
  }
  EXPECT_EQ(reduce("same.fe.h5 -o same.modes.h5 -q").code, 0);  // still an fe.h5
}

TEST_F(ReduceStage, OutputsThatAreOneFileAreRefusedBeforeTheWork) {
  // -o x.vtkhdf is also its own view, and --table could name -o: the second rename failed
  // after the reduction ("cannot move the finished output into place") and left the first.
  const std::pair<const char*, const char*> runs[] = {
      {"bar.fe.h5 -o x.vtkhdf", "-o x.vtkhdf and the view beside -o (--no-view: none) x.vtkhdf are the same file"},
      {"bar.fe.h5 -o y.modes.h5 --table y.modes.h5", "-o y.modes.h5 and --table y.modes.h5 are the same file"},
      {"bar.fe.h5 -o z.modes.h5 --table ./z.modes.vtkhdf", "and --table ./z.modes.vtkhdf are the same file"},
  };
  for (const auto& [args, needle] : runs) {
    const StageRun r = reduce(args);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  }
  for (const char* name : {"x.vtkhdf", "y.modes.h5", "y.modes.vtkhdf", "z.modes.h5", "z.modes.vtkhdf"})
    EXPECT_FALSE(std::filesystem::exists(dir / name)) << name;
  // Without the view, -o x.vtkhdf is one output.
  EXPECT_EQ(reduce("bar.fe.h5 -o x.vtkhdf --no-view -q").code, 0);
}

TEST_F(ReduceStage, NoBoundaryDofsAndTooManyModes) {
  std::string part = test::good_part();
  part = part.substr(0, part.find("[interfaces.root]"));
  test::write(dir / "free.toml", part);
  ASSERT_EQ(test::run_stage(SHIMMY_MESH_EXE, dir, "free.toml -o free.fe.h5 -q").code, 0);
  expect_failure("free.fe.h5", {"no boundary DOFs"});
  // An interface that ties every node leaves no internal DOF ("internal error: CHOLMOD:
  // symbolic analysis failed").
  std::string all = test::good_part();
  all = all.substr(0, all.find("[interfaces.tip]"));
  all.replace(all.find("min = [-0.1, -1.0, -1.0]"), 24, "min = [-1.0, -1.0, -1.0]");
  all.replace(all.find("max = [0.1, 21.0, 21.0]"), 23, "max = [101.0, 21.0, 21.0]\nsurface_only = false");
  test::write(dir / "all.toml", all);
  const StageRun tied = test::run_stage(SHIMMY_MESH_EXE, dir, "all.toml -o all.fe.h5 -q");
  ASSERT_EQ(tied.code, 0) << tied.err;
  expect_failure("all.fe.h5", {"part 'bar' has no internal DOFs: its interfaces tie every node"});
  expect_failure("bar.fe.h5 --modes 100000000", {"fixed-interface modes asked for", "internal DOFs"});
  // 100,000 free-free modes of a 37,746-DOF part went to a dense solve and exhausted the
  // memory (killed); more than the part has, or than the solver holds, is refused.
  expect_failure("bar.fe.h5 --free-free 100000000", {"full free-free modes asked for; at most", "DOFs"});
  EXPECT_EQ(reduce("bar.fe.h5 --modes -3").code, 2);
  // No mode below --max-frequency: the constraint modes alone, said so (it printed BLAS's
  // "DTRSM parameter number 11 had an illegal value" for the empty mode block).
  const StageRun low = reduce("bar.fe.h5 -o low.modes.h5 --max-frequency 1e-6");
  EXPECT_EQ(low.code, 0) << low.err;
  EXPECT_NE(low.err.find("no fixed-interface mode of part"), std::string::npos) << low.err;
  EXPECT_EQ((low.out + low.err).find("illegal value"), std::string::npos) << low.out << low.err;
}

TEST_F(ReduceStage, OptionChecksAreUsageErrorsNamingTheOption) {
  // Each check of the command line (io/cli.h) refuses at parsing, exit code 2, naming the
  // option, with no output file; a choice is read in any case.
  const std::pair<const char*, const char*> misuses[] = {
      {"--modes 3 --max-frequency 500", "excludes"},
      {"--max-frequency 0", "--max-frequency"},
      {"--rtol -1", "--rtol"},
      {"--damping 1.5", "--damping"},
      {"--check no_such.csv", "--check"},
      {"--eigensolver lanczos", "--eigensolver"},
      {"--shift -2", "--shift"},
      // NaN passed CLI11's own checks: NaN damping in modes.h5.
      {"--damping nan", "--damping: nan: expected a number from 0 to 1"},
      {"--shift inf", "--shift: inf: expected a finite number >= 0"}};
  for (const auto& [args, needle] : misuses) {
    const StageRun r = reduce(std::string("bar.fe.h5 -o out.modes.h5 -q ") + args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out.modes.h5")) << args;
  }
  const StageRun upper = reduce("bar.fe.h5 -o upper.modes.h5 --modes 2 --eigensolver SPECTRA -q");
  ASSERT_EQ(upper.code, 0) << upper.err;
  const std::string options = shimmy::io::h5::File::open(dir / "upper.modes.h5").root().string_attribute("options");
  EXPECT_NE(options.find("eigensolver = \"spectra\""), std::string::npos) << options;
}

TEST_F(ReduceStage, DamagedIndexDataInFeFilesIsRefusedNamingTheDataset) {
  // Index and shape data were trusted: out-of-range RBE3 nodes, weights of another length,
  // a huge master offset or a duplicated boundary index crashed the stage or gave garbage
  // with exit code 0. Each must be refused, naming the dataset, with no output.
  const std::string python = SHIMMY_SYSTEM_PYTHON;
  if (test::run(python + " -c 'import h5py' 2>/dev/null") != 0) GTEST_SKIP() << "Debian python3-h5py not installed";
  const std::pair<const char*, std::vector<std::string>> damages[] = {
      {"g = f['interfaces/tip']; n = g['nodes'][()]; n[0] = 10**9; del g['nodes']; g['nodes'] = n",
       {"interfaces/tip", "nodes"}},
      {"g = f['interfaces/tip']; w = g['weights'][()]; del g['weights']; g['weights'] = w[:-1]",
       {"interfaces/tip", "weights"}},
      {"o = f['coupling/master_offset'][()]; o[-1] = 10**12; del f['coupling/master_offset']; "
       "f['coupling/master_offset'] = o",
       {"master_offset"}},
      {"b = f['coupling/boundary'][()]; b[1] = b[0]; del f['coupling/boundary']; f['coupling/boundary'] = b",
       {"/coupling/boundary", "twice"}},
      {"x = f['nodes'][()]; x[3, 1] = float('nan'); del f['nodes']; f['nodes'] = x", {"/nodes", "NaN"}},
      // Values: an off-diagonal entry of K changed on one side only, a NaN in M, and a
      // column whose rows are out of order (which Eigen's sparse code would misread).
      {"d = f['K/data'][()]; i = f['K/indices'][()]; p = f['K/indptr'][()]; k = p[0] + (1 if i[p[0]] == 0 else 0); "
       "d[k] = 1.5 * d[k] + 1.0; f['K/data'][...] = d",
       {"/K", "not symmetric"}},
      {"d = f['M/data'][()]; d[7] = float('nan'); f['M/data'][...] = d", {"/M", "expected finite"}},
      {"i = f['K/indices'][()]; i[0], i[1] = i[1], i[0]; f['K/indices'][...] = i", {"/K", "expected ascending rows"}},
      // An unknown coupling was read as rbe2, a NaN or negative lumped mass as written.
      {"import numpy; f['interfaces/tip'].attrs['coupling'] = numpy.bytes_('rbe9')",
       {"interfaces/tip", "coupling 'rbe9': expected rbe2 or rbe3"}},
      {"m = f['M_lumped'][()]; m[4] = -1.0; f['M_lumped'][...] = m", {"/M_lumped[4] = -1"}},
  };
  for (const auto& [code, needles] : damages) {
    SCOPED_TRACE(code);
    std::filesystem::copy_file(dir / "bar.fe.h5", dir / "damaged.fe.h5",
                               std::filesystem::copy_options::overwrite_existing);
    test::write(dir / "damage.py",
                fmt::format("import h5py\nf = h5py.File('damaged.fe.h5', 'r+')\n{}\nf.close()\n", code));
    ASSERT_EQ(test::run(fmt::format("cd '{}' && {} damage.py", dir.string(), python)), 0);
    std::vector<std::string> all = needles;
    all.push_back("damaged.fe.h5");
    expect_failure("damaged.fe.h5", all);
  }
}

}  // namespace
}  // namespace shimmy
