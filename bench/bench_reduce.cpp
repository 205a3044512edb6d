// Benchmark of shimmy-reduce (prints figures; not a test).
//
// A Tet10 steel block 0.05 x 0.05 x 1 m at about 30k, 100k and 300k DOFs with three
// interfaces of 6 boundary DOFs (18 in all) and 10 fixed-interface modes: wall time and
// peak memory of the whole reduction (constraint modes, fixed-interface modes,
// orthogonalisation, invariants), against (a) Debian's CalculiX computing the 10 clamped
// frequencies of the same mesh (the interface nodes fixed; single thread) and (b) one
// CHOLMOD factorisation of K_ii alone. Each measurement runs in its own child process.
//
//   bench_reduce [--sizes 30000,100000,300000]

#include "bench/bench_support.h"
#include "mesh/assembly.h"
#include "mesh/inp_writer.h"
#include "mesh/fe_model.h"
#include "mesh/surface.h"
#include "mesh/tet_mesher.h"
#include "reduce/craig_bampton.h"
#include "reduce/invariants.h"
#include "reduce/modes_file.h"

#include <Eigen/CholmodSupport>
#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

namespace {

using namespace shimmy;
using Clock = std::chrono::steady_clock;

struct Measured {
  double seconds = 0;
  double peak_mb = 0;
  int status = -1;
};

double rss_now_mb() {
  std::ifstream in("/proc/self/statm");
  long pages = 0, resident = 0;
  in >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

/// Runs `work` in a forked child; peak memory is the child's maximum resident set minus what
/// it inherited.
Measured in_child(const std::function<void()>& work) {
  const double inherited = rss_now_mb();
  const auto t0 = Clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    try {
      work();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_reduce: %s\n", e.what());
      _exit(1);
    }
    _exit(0);
  }
  int status = 0;
  rusage u{};
  wait4(pid, &status, 0, &u);
  return {std::chrono::duration<double>(Clock::now() - t0).count(), static_cast<double>(u.ru_maxrss) / 1024.0 - inherited,
          WIFEXITED(status) ? WEXITSTATUS(status) : -1};
}

mesh::TriangleSurface block_surface() { return mesh::box_surface(Vector3(1.0, 0.05, 0.05)); }

mesh::InterfaceSpec box_interface(const std::string& name, const Vector3& master, const Vector3& lo, const Vector3& hi,
                                  mesh::Coupling coupling) {
  mesh::InterfaceSpec s;
  s.name = name;
  s.where = "bench";
  s.master = master;
  s.dofs = {true, true, true, true, true, true};
  s.coupling = coupling;
  s.selection.kind = mesh::SelectionKind::box;
  s.selection.box_min = lo;
  s.selection.box_max = hi;
  return s;
}

void one_size(Index target_dofs) {
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("shimmy-bench-reduce-{}", target_dofs);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);

  mesh::TetMeshOptions options;
  options.size = 0.02;
  for (int pass = 0; pass < 2; ++pass) {
    const Index dofs = 3 * mesh::tetrahedralize(block_surface(), options).n_nodes();
    options.size *= std::cbrt(static_cast<double>(dofs) / static_cast<double>(target_dofs));
  }
  mesh::FeModel model;
  model.part_name = "block";
  model.mesh = mesh::tetrahedralize(block_surface(), options);
  model.material = mesh::Material{"steel", 2e11, 0.3, 7860};
  model.matrices = mesh::assemble(model.mesh, model.material, {.progress = false});
  const double e = 1e-9;
  model.interfaces = mesh::build_interfaces(
      model.mesh, {box_interface("root", {0, 0.025, 0.025}, {-e, -1, -1}, {e, 1, 1}, mesh::Coupling::rbe2),
                   box_interface("tip", {1, 0.025, 0.025}, {1 - e, -1, -1}, {1 + e, 1, 1}, mesh::Coupling::rbe2),
                   box_interface("mid", {0.5, 0.025, 0.05}, {0.47, -1, 0.05 - e}, {0.53, 1, 0.05 + e}, mesh::Coupling::rbe3)});
  model.coupling = mesh::build_coupling(model.mesh, model.interfaces);

  // (a) CalculiX: the 10 lowest frequencies with the interface nodes clamped.
  {
    mesh::VolumeMesh deck = model.mesh;
    std::vector<Index> fixed;
    for (const auto& itf : model.interfaces) fixed.insert(fixed.end(), itf.nodes.begin(), itf.nodes.end());
    deck.node_sets = {{"FIX", fixed}};
    mesh::write_inp(deck, dir / "clamped.inp",
                    "*BOUNDARY\nFIX, 1, 3\n*MATERIAL, NAME=STEEL\n*ELASTIC\n2.0e11, 0.3\n*DENSITY\n7860.\n"
                    "*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n*STEP\n*FREQUENCY\n10\n*END STEP\n");
  }

  // (b) one CHOLMOD factorisation of K_ii (the interface DOFs removed).
  const Measured factor = in_child([&] {
    const SparseMatrix tt = model.coupling.T.transpose();
    std::vector<bool> is_boundary(static_cast<std::size_t>(model.coupling.n_independent()), false);
    for (Index b : model.coupling.boundary) is_boundary[static_cast<std::size_t>(b)] = true;
    const SparseMatrix k_hat = tt * model.matrices.stiffness * model.coupling.T;
    std::vector<int> map(is_boundary.size(), -1);
    int n = 0;
    for (std::size_t d = 0; d < is_boundary.size(); ++d) {
      if (!is_boundary[d]) map[d] = n++;
    }
    std::vector<Triplet> t;
    for (Index j = 0; j < k_hat.outerSize(); ++j) {
      for (SparseMatrix::InnerIterator it(k_hat, j); it; ++it) {
        const int r = map[static_cast<std::size_t>(it.row())];
        const int col = map[static_cast<std::size_t>(j)];
        if (r >= 0 && col >= 0 && r >= col) t.emplace_back(r, col, it.value());
      }
    }
    SparseMatrix k_ii(n, n);
    k_ii.setFromTriplets(t.begin(), t.end());
    const auto t0 = Clock::now();
    Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> llt;
    llt.cholmod().nmethods = 2;  // as shimmy-reduce: METIS and AMD, the better kept
    llt.cholmod().method[0].ordering = CHOLMOD_METIS;
    llt.cholmod().method[1].ordering = CHOLMOD_AMD;
    llt.compute(k_ii);
    if (llt.info() != Eigen::Success) throw std::runtime_error("factor failed");
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    std::ofstream(dir / "factor.txt") << seconds;
    std::fprintf(stderr, "  factor alone: %.2f s\n", seconds);
  });

  // The whole shimmy reduction.
  const Measured ours = in_child([&] {
    const reduce::ModeSet modes = reduce::craig_bampton(model, {.n_fixed_modes = 10, .progress = false});
    const reduce::Invariants inv = reduce::inertia_invariants(model.mesh.nodes, reduce::node_masses(model), modes.psi);
    std::fprintf(stderr, "  shimmy: first fixed-interface %.4f Hz, %ld elastic modes, mass %.4f kg\n", modes.fixed_interface_hz[0],
                 static_cast<long>(modes.n_modes()), inv.mass);
  });
  const bench::ChildRun ccx = bench::run_ccx(dir, "clamped");
  double factor_seconds = 0.0;
  std::ifstream(dir / "factor.txt") >> factor_seconds;

  fmt::print("{:>8} {:>4} | {:>8.2f} {:>8.0f} | {:>8.2f} {:>8.0f} | {:>8.2f} {:>8.0f} | {:>7.1f}x {:>6.2f}x\n", model.mesh.n_dofs(),
             model.coupling.boundary.size(), ours.seconds, ours.peak_mb, factor_seconds, factor.peak_mb, ccx.seconds, ccx.peak_mb,
             ccx.seconds / ours.seconds, ours.seconds / factor_seconds);
  std::fflush(stdout);
  if (ours.status != 0 || factor.status != 0 || ccx.status != 0) {
    fmt::print("   (exit status: shimmy {}, factor {}, ccx {})\n", ours.status, factor.status, ccx.status);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<Index> sizes = {30000, 100000, 300000};
  if (argc == 3 && std::string(argv[1]) == "--sizes") {
    sizes.clear();
    std::stringstream list(argv[2]);
    std::string item;
    while (std::getline(list, item, ',')) sizes.push_back(std::atoll(item.c_str()));
  }
  fmt::print("shimmy-reduce benchmark: Tet10 block, 3 interfaces (18 boundary DOFs), 10 fixed-interface modes\n");
  fmt::print("times in s (wall), memory in MB (peak resident, beyond the mesh already in memory for shimmy);\n"
             "factor = one CHOLMOD factorisation of K_ii alone (its peak includes forming K_ii)\n");
  fmt::print("{:>8} {:>4} | {:>8} {:>8} | {:>8} {:>8} | {:>8} {:>8} | {:>8} {:>7}\n", "DOFs", "n_b", "shimmy", "peak",
             "factor", "peak", "ccx", "peak", "ccx/ours", "ours/LLT");
  std::fflush(stdout);
  for (Index n : sizes) one_size(n);
  return 0;
}
