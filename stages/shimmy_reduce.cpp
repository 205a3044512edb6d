// shimmy-reduce: <part>.fe.h5 -> <part>.modes.h5 (+ <part>.modes.vtkhdf for ParaView)
//
// Craig-Bampton reduction of a meshed part: static constraint modes from one CHOLMOD
// factor of K_ii, fixed-interface normal modes by block shift-invert Lanczos on the same
// factor (or Spectra's single-vector solver, --eigensolver spectra),
// orthogonalisation, removal of the rigid-body vectors, FFRF inertia invariants, and the
// eigenfrequency tables; optionally compared against a reference table.
//
// Sample runs:
//   shimmy-reduce out/cylinder.fe.h5 -o out/cylinder.modes.h5                 (n_k = 0, as the study)
//   shimmy-reduce out/piston.fe.h5 -o out/piston.modes.h5 --modes 10 --free-free 12
//   shimmy-reduce out/link.fe.h5 -o out/link.modes.h5 --table link.csv
//   shimmy-reduce out/link.fe.h5 -o out/link.modes.h5 --check ref/link.csv --rtol 1e-6
//
// Steps: 1. options; 2. read fe.h5; 3. reduce; 4. invariants; 5. tables and check; 6. write.

#include "io/atomic_output.h"
#include "io/cli.h"
#include "io/error.h"
#include "io/progress.h"
#include "reduce/craig_bampton.h"
#include "reduce/modes_file.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <map>

int main(int argc, char** argv) {
  using namespace shimmy;
  io::CommandLine cli("shimmy-reduce: Craig-Bampton mode set of a meshed part", "shimmy-reduce",
                      "  shimmy-reduce out/cylinder.fe.h5 -o out/cylinder.modes.h5\n"
                      "  shimmy-reduce out/piston.fe.h5 -o out/piston.modes.h5 --modes 10 --free-free 12\n"
                      "  shimmy-reduce out/link.fe.h5 -o out/link.modes.h5 --check ref/link.csv --rtol 1e-6\n");
  std::string input;
  std::string output;
  std::string table;
  std::string check;
  std::string solver = "block";
  double rtol = 1e-6;
  bool no_view = false;
  reduce::ReduceOptions options;
  cli.option("fe", input, "Meshed part (fe.h5 from shimmy-mesh)").required();
  cli.option("-o,--output", output, "Output modes.h5 (default: <part>.modes.h5)");
  const io::Option modes_option =
      cli.option("--modes", options.n_fixed_modes, "Fixed-interface normal modes n_k (default 0)").non_negative();
  cli.option("--max-frequency", options.max_frequency_hz, "Keep all fixed-interface modes below this [Hz]")
      .positive()
      .excludes(modes_option);
  cli.option("--shift", options.shift_hz, "Shift of the shift-invert solver [Hz] (default 0)").non_negative();
  cli.option("--free-free", options.n_free_free, "Also solve this many full FE free-free modes, for comparison")
      .non_negative();
  cli.option("--table", table, "Write the eigenfrequency tables to this CSV file");
  cli.option("--check", check, "Compare with this reference CSV table; exit 1 on drift").existing_file();
  cli.option("--rtol", rtol, "Relative tolerance of --check (default 1e-6)").positive();
  cli.option("--damping", options.modal_damping, "Modal damping ratio of every elastic mode (default 0)")
      .in_range(0.0, 1.0);
  cli.option("--eigensolver", solver,
             "Fixed-interface mode solver: block (block shift-invert Lanczos, default) or spectra (Spectra's "
             "single-vector Lanczos, the cross-check)")
      .one_of({"block", "spectra"}, /*ignore_case=*/true);
  cli.flag("--no-view", no_view, "Do not write the ParaView (VTKHDF) view of the mode shapes");

  return cli.run(argc, argv, [&] {
    options.eigensolver = solver == "spectra" ? reduce::Eigensolver::spectra : reduce::Eigensolver::block_lanczos;
    // 1-2. Options and the meshed part.
    io::StepLog steps("reduce");  // the same "reduce:" lines as reduce::craig_bampton
    // M only where the full free-free solve needs K and M whole: the reduction reads it
    // once K_ii is factored (and again for the invariants), out of the factorisation's peak.
    mesh::FeModel model = mesh::read_fe_file(
        input, options.n_free_free > 0 ? mesh::FeFileMatrices::stiffness_and_mass : mesh::FeFileMatrices::stiffness);
    steps.lap("read fe.h5");
    const std::filesystem::path out =
        output.empty() ? std::filesystem::path(model.part_name + ".modes.h5") : std::filesystem::path(output);
    // The reference first: it is an input, which no output may replace (--check ref.csv
    // --table ref.csv had overwritten the reference with the run's own table, exit 0).
    std::optional<reduce::FrequencyTable> reference;
    if (!check.empty()) reference = reduce::read_frequency_table(check);
    // Every output path checked before the work, not after it.
    io::check_output_path(out, "-o");
    if (!table.empty()) io::check_output_path(table, "--table");
    {
      std::vector<std::pair<std::filesystem::path, std::string>> named{{out, "-o"}};
      if (!no_view) named.emplace_back(reduce::view_path(out), "the view beside -o (--no-view: none)");
      if (!table.empty()) named.emplace_back(table, "--table");
      io::check_distinct_outputs(named);
    }
    spdlog::info("shimmy-reduce: part '{}' ({} DOFs, {} boundary DOFs) -> {}", model.part_name, model.mesh.n_dofs(),
                 model.coupling.boundary.size(), out.string());
    io::set_log_prefix(model.part_name);

    // 3-4. Reduction and invariants.
    options.progress = !cli.common().quiet;
    // K leaves memory once partitioned, before the factorisation (the memory peak); M is
    // read for its blocks once K_ii is factored, and again for the invariants.
    const reduce::ModeSet modes = [&] {
      if (options.n_free_free > 0) {  // the full free-free solve needs K and M whole
        reduce::PartitionedMatrices blocks = reduce::partition(model);
        steps.lap("K_ii, K_ib, K_bb, M_ii, M_ib, M_bb");
        return reduce::craig_bampton(model, std::move(blocks), options);
      }
      reduce::PartitionedMatrices blocks =
          reduce::partition(model, reduce::PartitionBlocks::stiffness);  // gone with this scope
      steps.lap("K_ii, K_ib, K_bb");
      SparseMatrix().swap(model.matrices.stiffness);  // swap: assignment would keep the storage
      return reduce::craig_bampton(model, std::move(blocks), options, [&] {
        model.matrices.mass = mesh::read_fe_mass_matrix(input, model.mesh.n_dofs());
        reduce::PartitionedMatrices m = reduce::partition(model, reduce::PartitionBlocks::mass);
        SparseMatrix().swap(model.matrices.mass);
        return m;
      });
    }();
    steps.restart();
    if (model.matrices.mass.rows() == 0) {
      model.matrices.mass = mesh::read_fe_mass_matrix(input, model.mesh.n_dofs());
      steps.lap("M again");
    }
    // From the consistent mass: the FE kinetic energy exactly (reduce/invariants.h).
    const reduce::Invariants invariants =
        reduce::consistent_invariants(model.matrices.mass, model.mesh.nodes, modes.psi);
    steps.lap("inertia invariants");
    spdlog::info(
        "Craig-Bampton: {} constraint modes + {} fixed-interface modes; {} rigid-body vectors removed "
        "(|w^2| <= {:.2e}); {} elastic modes",
        modes.n_boundary, modes.n_fixed, modes.rigid_omega2.size(),
        modes.rigid_omega2.size() ? modes.rigid_omega2.cwiseAbs().maxCoeff() : 0.0, modes.n_modes());

    // 5. Tables.
    const reduce::FrequencyTable frequencies = reduce::frequency_table(modes);
    for (const auto& row : frequencies) spdlog::info("  {:<18} {:3d} {:12.4f} Hz", row.set, row.mode, row.frequency_hz);
    if (reference) {
      const auto problems = reduce::compare_frequency_tables(frequencies, *reference, rtol);
      if (!problems.empty()) {
        throw input_error("{}: eigenfrequencies drifted from the reference table {}:\n  {}", input, check,
                          fmt::join(problems, "\n  "));
      }
      spdlog::info("check: all {} reference frequencies within rtol {:.1e}", reference->size(), rtol);
    }

    // 6. Output.
    io::Provenance provenance;
    provenance.schema = reduce::k_modes_schema;
    provenance.schema_version = reduce::k_modes_schema_version;
    provenance.program = "shimmy-reduce";
    provenance.inputs = {io::hashed_input(input)};
    provenance.options = fmt::format(
        "n_fixed_modes = {}\nmax_frequency_hz = {}\nshift_hz = {}\nn_free_free = {}\n"
        "modal_damping = {}\neigensolver = \"{}\"\n",
        options.n_fixed_modes, options.max_frequency_hz, options.shift_hz, options.n_free_free, options.modal_damping,
        options.eigensolver == reduce::Eigensolver::spectra ? "spectra" : "block");
    // One set: modes.h5, its view and the table appear together or not at all (an
    // interrupt or a failure leaves the previous set whole, never a mix).
    io::OutputSet outputs;
    if (!table.empty()) reduce::write_frequency_table(outputs.add(table), frequencies);
    reduce::write_modes_file(outputs, out, model, modes, invariants, provenance, !no_view);
    outputs.commit();
    steps.lap("write modes.h5 and its view");
    spdlog::info("wrote {}", out.string());
  });
}
