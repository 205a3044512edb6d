// shimmy-mesh: part file (TOML) -> <part>.fe.h5
//
// Reads a part's geometry (a closed surface in any format assimp reads, meshed into
// quadratic tetrahedra by Gmsh; or a Gmsh .msh / Abaqus-CalculiX .inp volume mesh),
// assembles the sparse stiffness and mass matrices, ties the interfaces' master nodes to
// their node patches (RBE2/RBE3), and writes everything the reduce stage needs.
//
// Sample runs:
//   shimmy-mesh data/nose_gear/parts/upper_link.toml -o out/upper_link.fe.h5
//   shimmy-mesh part.toml -o part.fe.h5 -v        (Gmsh's own log too)
//
// Steps: 1. parse and echo options; 2. read and check the part file; 3. mesh and assemble;
// 4. print the summary; 5. write fe.h5 atomically.

#include "io/atomic_output.h"
#include "io/cli.h"
#include "io/provenance.h"
#include "mesh/fe_model.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cstdio>

int main(int argc, char** argv) {
  using namespace shimmy;
  io::CommandLine cli("shimmy-mesh: mesh a part and assemble its FE stiffness and mass matrices", "shimmy-mesh",
                      "  shimmy-mesh data/nose_gear/parts/upper_link.toml -o out/upper_link.fe.h5\n"
                      "  shimmy-mesh part.toml -o part.fe.h5 -v\n");
  std::string part_file;
  std::string output;
  cli.option("part", part_file, "Part file (TOML): geometry, material, mesh, interfaces").required();
  cli.option("-o,--output", output, "Output fe.h5 file (default: <part name>.fe.h5)");

  return cli.run(argc, argv, [&] {
    // 1-2. Options and part file.
    const mesh::PartSpec spec = mesh::read_part_spec(part_file);
    const std::filesystem::path out =
        output.empty() ? std::filesystem::path(spec.name + ".fe.h5") : std::filesystem::path(output);
    io::check_output_path(out, "-o");  // before meshing, not after
    spdlog::info("shimmy-mesh: part '{}' from {} -> {}", spec.name, spec.geometry.string(), out.string());
    io::set_log_prefix(spec.name);
    // Meshed fine and refused by shimmy-reduce later, without a word here.
    if (spec.interfaces.empty())
      spdlog::warn(
          "{}: no [interfaces]: the part is meshed, but shimmy-reduce needs at least one (a Craig-Bampton set is "
          "built on its interfaces' DOFs, docs/part-file.md)",
          spec.file.string());

    // 3. Mesh and assemble.
    const mesh::FeModel model = mesh::build_fe_model(spec, cli.common().verbose >= 2);

    // 4. Summary.
    spdlog::info("{}", mesh::summary(model));

    // 5. Output.
    io::Provenance provenance;
    provenance.program = "shimmy-mesh";
    provenance.inputs = {io::hashed_input(part_file), io::hashed_input(spec.geometry)};
    provenance.options = spec.effective_options;
    mesh::write_fe_file(out, model, provenance);
    spdlog::info("wrote {}", out.string());
  });
}
