// Benchmark of shimmy-mesh (prints figures; not a test).
//
// For Tet10 meshes of a 0.05 x 0.05 x 1 m steel block at about 30k, 100k and 300k DOFs:
// wall time of Gmsh meshing, of reading the mesh as an Abaqus deck, of assembling K and M,
// and of writing fe.h5, with peak memory; and, side by side on the same deck, Debian's
// CalculiX (single thread): input only (*NO ANALYSIS) and input + assembly + storing the
// matrices (*FREQUENCY, SOLVER=MATRIXSTORAGE).
//
//   bench_mesh                 all sizes, each in a fresh process
//   bench_mesh --dofs 300000   one size

#include "bench/bench_support.h"
#include "io/provenance.h"
#include "mesh/assembly.h"
#include "mesh/fe_model.h"
#include "mesh/inp_reader.h"
#include "mesh/inp_writer.h"
#include "mesh/surface.h"
#include "mesh/tet_mesher.h"

#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace {

using namespace shimmy;
using bench::ChildRun;
using bench::Clock;
using bench::run_ccx;
using bench::seconds_since;

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

mesh::TriangleSurface block_surface() { return mesh::box_surface(Vector3(1.0, 0.05, 0.05)); }

void write_deck(mesh::VolumeMesh m, const std::filesystem::path& path, const std::string& step) {
  std::vector<Index> root;
  for (Index i = 0; i < m.n_nodes(); ++i) {
    if (m.nodes(0, i) < 1e-12) root.push_back(i);
  }
  m.node_sets = {{"FIX", root}};
  mesh::write_inp(m, path,
                  "*BOUNDARY\nFIX, 1, 3\n*MATERIAL, NAME=STEEL\n*ELASTIC\n2.0e11, 0.3\n*DENSITY\n7860.\n"
                  "*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n" +
                      step);
}

int one_size(Index target_dofs) {
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("shimmy-bench-mesh-{}", target_dofs);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const mesh::TriangleSurface surface = block_surface();

  // 1. Gmsh: calibrate the size on a coarse mesh, then mesh at the target.
  mesh::TetMeshOptions options;
  options.size = 0.02;
  for (int pass = 0; pass < 2; ++pass) {
    const Index dofs = 3 * mesh::tetrahedralize(surface, options).n_nodes();
    options.size *= std::cbrt(static_cast<double>(dofs) / static_cast<double>(target_dofs));
  }
  auto t0 = Clock::now();
  mesh::VolumeMesh volume = mesh::tetrahedralize(surface, options);
  const double t_gmsh = seconds_since(t0);

  write_deck(volume, dir / "noanalysis.inp", "*NO ANALYSIS\n");
  write_deck(volume, dir / "assemble.inp", "*STEP\n*FREQUENCY, SOLVER=MATRIXSTORAGE\n*END STEP\n");

  // 2. shimmy: read the deck, assemble, write fe.h5.
  const double rss_before = peak_rss_mb();
  t0 = Clock::now();
  const mesh::InpDeck deck = mesh::read_inp(dir / "assemble.inp");
  const double t_read = seconds_since(t0);
  t0 = Clock::now();
  const mesh::FeMatrices fe =
      mesh::assemble(deck.mesh, mesh::Material{"steel", 2e11, 0.3, 7860.0}, {.progress = false});
  const double t_assemble = seconds_since(t0);
  mesh::FeModel model;
  model.part_name = "block";
  model.mesh = deck.mesh;
  model.matrices = fe;
  model.mass = mesh::mass_properties(model.mesh.nodes, fe.mass);
  model.quality = mesh::element_quality(model.mesh);
  model.coupling = mesh::build_coupling(model.mesh, {});
  t0 = Clock::now();
  mesh::write_fe_file(dir / "block.fe.h5", model, io::Provenance{"shimmy.fe", 1, "bench_mesh", {}, "", "SI"});
  const double t_write = seconds_since(t0);
  const double rss = peak_rss_mb();

  // 3. CalculiX on the same deck.
  const ChildRun ccx_input = run_ccx(dir, "noanalysis");
  const ChildRun ccx_assemble = run_ccx(dir, "assemble");

  const double ours = t_read + t_assemble;
  fmt::print(
      "{:>8} {:>9} {:>8.2f} | {:>7.2f} {:>8.2f} {:>7.2f} {:>8.0f} | {:>8.2f} {:>9.2f} {:>8.0f} | {:>6.2f}x {:>6.2f}x\n",
      deck.mesh.n_dofs(), fe.stiffness.nonZeros(), t_gmsh, t_read, t_assemble, t_write, std::max(rss, rss_before),
      ccx_input.seconds, ccx_assemble.seconds, ccx_assemble.peak_mb, ccx_assemble.seconds / ours,
      ccx_assemble.seconds / t_assemble);
  if (ccx_input.status != 0 || ccx_assemble.status != 0)
    fmt::print("   (ccx exit status {} / {})\n", ccx_input.status, ccx_assemble.status);
  std::filesystem::remove_all(dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "--dofs") return one_size(std::atoll(argv[2]));
  fmt::print("shimmy-mesh benchmark: Tet10 block 0.05 x 0.05 x 1 m, single thread; times in s, memory in MB\n");
  fmt::print("{:>8} {:>9} {:>8} | {:>7} {:>8} {:>7} {:>8} | {:>8} {:>9} {:>8} | {:>7} {:>7}\n", "DOFs", "nnz(K)",
             "gmsh", "read", "assemble", "write", "peak", "ccx in", "ccx in+KM", "ccx peak", "ccx/ours", "ccx/asm");
  std::fflush(stdout);
  for (Index dofs : {30000, 100000, 300000}) {
    const int status = std::system(fmt::format("'{}' --dofs {}", argv[0], dofs).c_str());
    if (status != 0) return 1;
  }
  fmt::print("ours = read + assemble of the same .inp deck; ccx in+KM = input, assembly and storing K and M\n");
  return 0;
}
