#include "mesh/inp_writer.h"

#include "io/error.h"

#include <fmt/format.h>

#include <fstream>

namespace shimmy::mesh {
namespace {
const char* abaqus_name(ElementType type) {
  switch (type) {
    case ElementType::tet4:
      return "C3D4";
    case ElementType::tet10:
      return "C3D10";
    case ElementType::hex8:
      return "C3D8";
    case ElementType::hex20:
      return "C3D20";
    case ElementType::hex20r:
      return "C3D20R";
  }
  return "?";
}
}  // namespace

void write_inp(const VolumeMesh& mesh, const std::filesystem::path& path, std::string_view tail) {
  std::ofstream o(path);
  if (!o) throw input_error("{}: cannot write the Abaqus/CalculiX deck", path.string());
  o << "*NODE, NSET=NALL\n";
  for (Index i = 0; i < mesh.n_nodes(); ++i) {
    o << fmt::format("{}, {:.17g}, {:.17g}, {:.17g}\n", i + 1, mesh.nodes(0, i), mesh.nodes(1, i), mesh.nodes(2, i));
  }
  Index label = 1;
  for (const auto& block : mesh.blocks) {
    o << "*ELEMENT, TYPE=" << abaqus_name(block.type) << ", ELSET=EALL\n";
    for (Index e = 0; e < block.size(); ++e) {
      o << label++;
      for (Index a = 0; a < block.connectivity.rows(); ++a) o << ", " << block.connectivity(a, e) + 1;
      o << '\n';
    }
  }
  for (const auto& [name, nodes] : mesh.node_sets) {
    o << "*NSET, NSET=" << name << '\n';
    for (Index node : nodes) o << node + 1 << ",\n";
  }
  o << tail;
  if (!o) throw input_error("{}: write error", path.string());
}

}  // namespace shimmy::mesh
