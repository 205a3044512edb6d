// shimmy-assemble: model.toml -> model.h5
//
// Reads and checks a multibody model (bodies, markers, joints, force elements, tires,
// parameters), prints its DOF budget in the form of REFERENCE.md section 5, refuses
// redundant constraints (naming the joint), reports bodies left with free motion, and
// writes one self-contained model.h5 that shimmy-analyse reads.
//
// Sample runs:
//   shimmy-assemble data/caster/model.toml -o out/model.h5
//   shimmy-assemble model.toml -o model.h5 --allow-redundant   (report, but write anyway)
//
// Steps: 1. options; 2. read and check the model; 3. budget and rank; 4. write.

#include "assemble/budget.h"
#include "assemble/model_file.h"
#include "assemble/model_h5.h"
#include "io/atomic_output.h"
#include "io/cli.h"
#include "io/error.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <fstream>
#include <sstream>

int main(int argc, char** argv) {
  using namespace shimmy;
  io::CommandLine cli("shimmy-assemble: check a multibody model and write model.h5", "shimmy-assemble",
                      "  shimmy-assemble data/caster/model.toml -o out/model.h5\n", io::MallocSetup::in_process);
  std::string input, output;
  bool allow_redundant = false;
  cli.option("model", input, "Model file (model.toml)").required();
  cli.option("-o,--output", output, "Output model.h5 (default: model.h5)");
  cli.flag("--allow-redundant", allow_redundant, "Write the model even with redundant constraints");
  return cli.run(argc, argv, [&] {
    // 2. Read and check.
    const assemble::Model model = assemble::read_model_file(input);
    for (const std::string& w : model.warnings) spdlog::warn("{}", w);
    // Allowed (a body in free flight), but an equilibrium of it under gravity fails later
    // with a residual that names no body.
    for (const int b : assemble::unheld_bodies(model))
      spdlog::warn(
          "{}: body '{}' is attached to nothing: no joint, force element or tire acts at its markers, so "
          "it flies freely (it has no equilibrium under gravity)",
          model.bodies[static_cast<std::size_t>(b)].source, model.bodies[static_cast<std::size_t>(b)].name);
    std::ifstream in(input);
    std::stringstream text;
    text << in.rdbuf();
    const std::filesystem::path out =
        output.empty() ? std::filesystem::path("model.h5") : std::filesystem::path(output);
    io::check_output_path(out, "-o");
    const assemble::Multibody mb(model);
    // 3. Budget and rank at the initial configuration.
    const auto u0 = mb.initial_state();
    const auto p0 = model.parameter_values();
    const assemble::Budget budget = assemble::dof_budget(mb, u0, p0);
    spdlog::info("shimmy-assemble: model '{}' from {}: {} bodies, {} markers, {} joints, {} force elements, {} tires",
                 model.name, input, model.bodies.size(), model.markers.size(), model.joints.size(), model.forces.size(),
                 model.tires.size());
    for (const auto& b : model.bodies)
      if (b.flexible)
        spdlog::info("  flexible body '{}': {} modes from {} (mass {:.6g} kg, modal damping {})", b.name,
                     b.flexible->modes(), b.flexible->file, b.flexible->mass, b.flexible->damping_ratio);
    spdlog::info("DOF budget:\n{}", assemble::format_budget(budget));
    for (const auto& f : budget.free_motion) spdlog::info("  {}", f);
    if (!budget.redundant.empty()) {
      std::string msg;
      for (const auto& r : budget.redundant) msg += "\n  " + r;
      if (!allow_redundant)
        throw input_error("{}: redundant constraints (the rank of Phi_q is {} for {} equations):{}", input, budget.rank,
                          budget.joint_constraints, msg);
      spdlog::warn("redundant constraints:{}", msg);
    }
    // 4. Write.
    io::Provenance pv;
    pv.program = "shimmy-assemble";
    pv.inputs.push_back(io::hashed_input(input));
    for (const auto& b : model.bodies)
      if (b.flexible) pv.inputs.push_back(io::InputFile{b.flexible->file, b.flexible->sha256});
    pv.options = fmt::format("allow_redundant = {}\n", allow_redundant);
    assemble::write_model_h5(out, mb, text.str(), budget, pv);
    if (budget.redundant.empty())
      spdlog::info("wrote {} ({} states, {} finite eigenvalues expected)", out.string(), mb.dimension(),
                   mb.finite_eigenvalue_count());
    else  // the count from the equations would be wrong (it was negative)
      spdlog::info(
          "wrote {} ({} states; {} independent states by the constraints' rank; shimmy-analyse refuses the model "
          "where its constraints are redundant)",
          out.string(), mb.dimension(), budget.independent_states);
  });
}
