// Benchmark of shimmy-reduce (prints figures; not a test).
//
// A Tet10 steel block 0.05 x 0.05 x 1 m at about 30k, 100k and 300k DOFs with three
// interfaces of 6 boundary DOFs (18 in all) and 10 fixed-interface modes. Measured side by
// side in one run, each in its own process (wall time, peak resident memory):
//   shimmy     the shimmy-reduce stage on the part's fe.h5: read, reduce (constraint modes,
//              block-Lanczos fixed-interface modes, orthogonalisation), invariants, and
//              writing modes.h5 and its ParaView view;
//   spectra    the same stage with --eigensolver spectra (single-vector shift-invert
//              Lanczos on the same factor): the baseline of the block solver;
//   factor     one CHOLMOD factorisation of K_ii alone, with shimmy's ordering (nested
//              dissection of the node graph), K_ii partitioned beforehand and not timed;
//   ccx        Debian's CalculiX computing the 10 clamped frequencies of the same mesh
//              (the interface nodes fixed; single thread): reading, assembly and solve.
// Every process runs with the same malloc settings (huge pages, no mmap: io::tune_malloc_for_large_arrays,
// io/memory.h), ccx included.
//
//   bench_reduce [--sizes 30000,100000,300000] [--no-ccx] [--no-spectra] [--keep]
// (--keep leaves the meshes, decks and logs in the temporary folder.)

#include "bench/bench_support.h"
#include "io/memory.h"
#include "io/provenance.h"
#include "mesh/assembly.h"
#include "mesh/fe_model.h"
#include "mesh/inp_writer.h"
#include "mesh/surface.h"
#include "mesh/tet_mesher.h"
#include "reduce/craig_bampton.h"
#include "reduce/sparse_cholesky.h"

#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>

namespace {

using namespace shimmy;
using bench::Clock;

/// Runs `work` in a forked child: wall time and the child's peak resident memory.
bench::ChildRun in_child(const std::function<void()>& work) {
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
  return {bench::seconds_since(t0), static_cast<double>(u.ru_maxrss) / 1024.0,
          WIFEXITED(status) ? WEXITSTATUS(status) : -1};
}

/// Runs a program with arguments, stdout and stderr to `log`.
bench::ChildRun run_program(const std::vector<std::string>& args, const std::filesystem::path& log) {
  const auto t0 = Clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    if (std::freopen(log.c_str(), "w", stdout) == nullptr || std::freopen(log.c_str(), "a", stderr) == nullptr)
      _exit(127);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  rusage u{};
  wait4(pid, &status, 0, &u);
  return {bench::seconds_since(t0), static_cast<double>(u.ru_maxrss) / 1024.0,
          WIFEXITED(status) ? WEXITSTATUS(status) : -1};
}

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

struct Flags {
  bool ccx = true;
  bool spectra = true;
  bool keep = false;
};

void one_size(Index target_dofs, const Flags& flags) {
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("shimmy-bench-reduce-{}", target_dofs);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);

  const mesh::TriangleSurface block = mesh::box_surface(Vector3(1.0, 0.05, 0.05));
  mesh::TetMeshOptions options;
  options.size = 0.02;
  for (int pass = 0; pass < 2; ++pass) {
    const Index dofs = 3 * mesh::tetrahedralize(block, options).n_nodes();
    options.size *= std::cbrt(static_cast<double>(dofs) / static_cast<double>(target_dofs));
  }
  mesh::FeModel model;
  model.part_name = "block";
  model.mesh = mesh::tetrahedralize(block, options);
  model.mesh.source = (dir / "block.fe.h5").string();
  model.material = mesh::Material{"steel", 2e11, 0.3, 7860};
  model.matrices = mesh::assemble(model.mesh, model.material, {.progress = false});
  const double e = 1e-9;
  model.interfaces = mesh::build_interfaces(
      model.mesh,
      {box_interface("root", {0, 0.025, 0.025}, {-e, -1, -1}, {e, 1, 1}, mesh::Coupling::rbe2),
       box_interface("tip", {1, 0.025, 0.025}, {1 - e, -1, -1}, {1 + e, 1, 1}, mesh::Coupling::rbe2),
       box_interface("mid", {0.5, 0.025, 0.05}, {0.47, -1, 0.05 - e}, {0.53, 1, 0.05 + e}, mesh::Coupling::rbe3)});
  model.coupling = mesh::build_coupling(model.mesh, model.interfaces);
  model.mass = mesh::mass_properties(model.mesh.nodes, model.matrices.mass);
  io::Provenance provenance;
  provenance.program = "bench_reduce";
  mesh::write_fe_file(dir / "block.fe.h5", model, provenance);

  // CalculiX deck: the 10 lowest frequencies with the interface nodes clamped.
  {
    mesh::VolumeMesh deck = model.mesh;
    std::vector<Index> fixed;
    for (const auto& itf : model.interfaces) fixed.insert(fixed.end(), itf.nodes.begin(), itf.nodes.end());
    deck.node_sets = {{"FIX", fixed}};
    mesh::write_inp(deck, dir / "clamped.inp",
                    "*BOUNDARY\nFIX, 1, 3\n*MATERIAL, NAME=STEEL\n*ELASTIC\n2.0e11, 0.3\n*DENSITY\n7860.\n"
                    "*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL\n*STEP\n*FREQUENCY\n10\n*END STEP\n");
  }

  // The bare factorisation of K_ii, partitioned and ordered as shimmy-reduce does it.
  double factor_seconds = 0.0;
  const bench::ChildRun factor = in_child([&] {
    const reduce::PartitionedMatrices blocks = reduce::partition(model);
    const std::vector<Index> group = reduce::node_groups(model, blocks.internal);
    const auto t0 = Clock::now();
    const reduce::SparseCholesky llt(blocks.k_ii, group);
    const double seconds = bench::seconds_since(t0);
    std::ofstream(dir / "factor.txt") << seconds;
    std::fprintf(stderr, "  factor alone: %.2f s (%.3g nonzeros in L, %.0f MB, %.3g flop)\n", seconds,
                 llt.factor_nonzeros(), llt.factor_megabytes(), llt.factor_flops());
  });
  std::ifstream(dir / "factor.txt") >> factor_seconds;

  const std::string input = (dir / "block.fe.h5").string();
  const bench::ChildRun ours = run_program(
      {SHIMMY_REDUCE_EXE, input, "-o", (dir / "block.modes.h5").string(), "--modes", "10", "-vv"}, dir / "shimmy.log");
  bench::ChildRun spectra;
  if (flags.spectra) {
    spectra = run_program({SHIMMY_REDUCE_EXE, input, "-o", (dir / "spectra.modes.h5").string(), "--modes", "10",
                           "--eigensolver", "spectra", "--no-view", "-vv"},
                          dir / "spectra.log");
  }
  bench::ChildRun ccx;
  if (flags.ccx) ccx = bench::run_ccx(dir, "clamped");
  // The stage's own breakdown; "reduce" is the sum of its steps but reading fe.h5 and
  // writing modes.h5 (and the process start): the reduction proper, with the invariants.
  double reduce_seconds = 0.0;
  {
    std::ifstream log(dir / "shimmy.log");
    for (std::string line; std::getline(log, line);) {
      if (line.find("reduce:") == std::string::npos) continue;
      std::fprintf(stderr, "  %s\n", line.c_str());
      // io::StepLog's lines: "reduce: <step>   <seconds> s   <MiB> MiB (peak <MiB> MiB)".
      static const std::regex step(R"(reduce: (.*\S)\s+([0-9.]+) s\s+[0-9]+ MiB)");
      std::smatch m;
      if (!std::regex_search(line, m, step)) continue;
      const bool io = m[1].str() == "read fe.h5" || m[1].str().starts_with("write modes.h5");
      if (!io) reduce_seconds += std::stod(m[2].str());
    }
  }

  auto cell = [](const bench::ChildRun& r, bool ran) {
    return ran ? fmt::format("{:>8.2f} {:>7.0f}", r.seconds, r.peak_mb) : fmt::format("{:>8} {:>7}", "-", "-");
  };
  fmt::print("{:>8} {:>4} | {} {:>7.2f} | {} | {} | {} | {:>8} {:>8} {:>8}\n", model.mesh.n_dofs(),
             model.coupling.boundary.size(), cell(ours, true), reduce_seconds, cell(spectra, flags.spectra),
             fmt::format("{:>8.2f} {:>7.0f}", factor_seconds, factor.peak_mb), cell(ccx, flags.ccx),
             flags.ccx ? fmt::format("{:.1f}x", ccx.seconds / ours.seconds) : "-",
             flags.spectra ? fmt::format("{:.2f}x", spectra.seconds / ours.seconds) : "-",
             fmt::format("{:.2f}x", ours.seconds / factor_seconds));
  std::fflush(stdout);
  if (ours.status != 0 || factor.status != 0 || (flags.ccx && ccx.status != 0) ||
      (flags.spectra && spectra.status != 0)) {
    fmt::print("   (exit status: shimmy {}, spectra {}, factor {}, ccx {}; logs in {})\n", ours.status, spectra.status,
               factor.status, ccx.status, dir.string());
    return;
  }
  if (!flags.keep) std::filesystem::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv) {
  io::tune_malloc_for_large_arrays(argv);
  std::vector<Index> sizes = {30000, 100000, 300000};
  Flags flags;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--sizes" && k + 1 < argc) {
      sizes.clear();
      std::stringstream list(argv[++k]);
      for (std::string item; std::getline(list, item, ',');) sizes.push_back(std::atoll(item.c_str()));
    } else if (a == "--no-ccx") {
      flags.ccx = false;
    } else if (a == "--no-spectra") {
      flags.spectra = false;
    } else if (a == "--keep") {
      flags.keep = true;
    } else {
      std::fprintf(stderr, "usage: bench_reduce [--sizes N,N,...] [--no-ccx] [--no-spectra] [--keep]\n");
      return 2;
    }
  }
  fmt::print(
      "shimmy-reduce benchmark: Tet10 block, 3 interfaces (18 boundary DOFs), 10 fixed-interface modes\n"
      "times in s (wall), memory in MB (peak resident of the process);\n"
      "shimmy / spectra = the shimmy-reduce stage with the block / Spectra eigensolver (read, reduce, write);\n"
      "reduce = the stage's steps but reading fe.h5 and writing modes.h5 (from its -vv log);\n"
      "factor = one CHOLMOD factorisation of K_ii alone (its peak includes the mesh and forming K_ii)\n");
  fmt::print("{:>8} {:>4} | {:>8} {:>7} {:>7} | {:>8} {:>7} | {:>8} {:>7} | {:>8} {:>7} | {:>8} {:>8} {:>8}\n", "DOFs",
             "n_b", "shimmy", "peak", "reduce", "spectra", "peak", "factor", "peak", "ccx", "peak", "ccx/ours",
             "spec/ours", "ours/LLT");
  std::fflush(stdout);
  for (Index n : sizes) one_size(n, flags);
  return 0;
}
