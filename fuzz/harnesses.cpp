#include "fuzz/harnesses.h"

#include "assemble/model_file.h"
#include "assemble/model_h5.h"
#include "assemble/multibody.h"
#include "io/error.h"
#include "mesh/assembly.h"
#include "mesh/fe_model.h"
#include "mesh/inp_reader.h"
#include "mesh/mass_properties.h"
#include "mesh/msh_check.h"
#include "mesh/part_spec.h"
#include "mesh/tet_mesher.h"
#include "reduce/modes_file.h"

#include <spdlog/spdlog.h>

#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace shimmy::fuzz {
namespace {}  // namespace

const std::filesystem::path& scratch_directory() {
  // Never destroyed: the exit handler that removes the folder runs after static destructors.
  static const std::filesystem::path* dir = [] {
    spdlog::set_level(spdlog::level::off);  // readers' warnings, once per input, are noise here
    auto* d = new std::filesystem::path(std::filesystem::temp_directory_path() /
                                        ("shimmy-fuzz-" + std::to_string(::getpid())));
    std::filesystem::create_directories(*d);
    std::ofstream(*d / "part.stl") << "solid empty\nendsolid empty\n";
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch_directory(), ec);
    });
    return d;
  }();
  return *dir;
}

namespace {

/// What the mesh stage does with a volume mesh it has read: assembly (which refuses
/// inverted and degenerate elements), mass properties and element quality. Small meshes
/// only: a fuzzer's input can name a million nodes in a few bytes.
void use_volume_mesh(mesh::VolumeMesh mesh) {
  mesh::remove_unreferenced_nodes(mesh);
  if (mesh.n_nodes() > 20000) return;
  const mesh::FeMatrices m = mesh::assemble(mesh, mesh::Material{}, {.progress = false});
  (void)mesh::mass_properties(mesh.nodes, m.mass);
  (void)mesh::element_quality(mesh);
}

}  // namespace

const std::vector<TargetInfo>& targets() {
  static const std::vector<TargetInfo> all = {
      {Target::part_file, "part_file", ".toml"},
      {Target::model_file, "model_file", ".toml"},
      {Target::inp, "inp", ".inp"},
      {Target::msh, "msh", ".msh"},
      {Target::fe_h5, "fe_h5", ".fe.h5"},
      {Target::modes_h5, "modes_h5", ".modes.h5"},
      {Target::model_h5, "model_h5", ".h5"},
  };
  return all;
}

bool run_one(Target target, std::span<const std::uint8_t> bytes) {
  std::string_view extension;
  for (const auto& t : targets()) {
    if (t.target == target) extension = t.extension;
  }
  const auto path = scratch_directory() / ("input" + std::string(extension));
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  try {
    switch (target) {
      case Target::part_file:
        (void)mesh::read_part_spec(path);
        break;
      case Target::model_file: {
        const assemble::Model model = assemble::read_model_file(path);
        const assemble::Multibody mb(model);
        break;
      }
      case Target::inp:
        use_volume_mesh(mesh::read_inp(path).mesh);
        break;
      case Target::msh:
        mesh::check_msh_structure(path);
        use_volume_mesh(mesh::read_msh(path));
        break;
      case Target::fe_h5:
        (void)mesh::read_fe_file(path);
        break;
      case Target::modes_h5:
        (void)reduce::read_modes_file(path);
        break;
      case Target::model_h5: {
        const assemble::Model model = assemble::read_model_h5(path);
        const assemble::Multibody mb(model);
        break;
      }
    }
  } catch (const InputError&) {
    return false;
  } catch (const NumericalError&) {
    return false;
  }
  return true;
}

}  // namespace shimmy::fuzz
