#include "mesh/fe_model.h"

#include "io/error.h"
#include "mesh/inp_reader.h"
#include "mesh/surface.h"
#include "mesh/tet_mesher.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

namespace shimmy::mesh {
namespace {

class Stopwatch {
 public:
  double lap() {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - m_last).count();
    m_last = now;
    return s;
  }

 private:
  std::chrono::steady_clock::time_point m_last = std::chrono::steady_clock::now();
};

}  // namespace

VolumeMesh load_part_mesh(const PartSpec& spec, bool verbose) {
  VolumeMesh mesh;
  switch (spec.kind) {
    case GeometryKind::surface: {
      TriangleSurface surface = read_surface(spec.geometry, spec.length_scale);
      const SurfaceReport report = require_closed_surface(surface);
      spdlog::info("surface: {} vertices, {} triangles, enclosed volume {:.6g} m^3", surface.vertices.cols(),
                   surface.n_triangles(), report.signed_volume);
      TetMeshOptions options = spec.meshing;
      options.verbose = verbose;
      mesh = tetrahedralize(surface, options);
      break;
    }
    case GeometryKind::gmsh_volume:
      mesh = read_msh(spec.geometry, verbose);
      mesh.nodes *= spec.length_scale;
      break;
    case GeometryKind::abaqus_volume: {
      InpDeck deck = read_inp(spec.geometry);
      for (const auto& w : deck.warnings) spdlog::warn("{}", w);
      mesh = std::move(deck.mesh);
      mesh.nodes *= spec.length_scale;
      break;
    }
  }
  remove_unreferenced_nodes(mesh);
  return mesh;
}

FeModel build_fe_model(const PartSpec& spec, bool verbose) {
  FeModel model;
  model.part_name = spec.name;
  model.material = spec.material;
  Stopwatch clock;
  model.mesh = load_part_mesh(spec, verbose);
  spdlog::info("mesh: {} nodes, {} elements ({:.2f} s)", model.mesh.n_nodes(), model.mesh.n_elements(), clock.lap());
  model.matrices = assemble(model.mesh, model.material, spec.assembly);
  spdlog::info("assembly: {} DOFs, {} stored entries in K, {} in M ({:.2f} s)", model.mesh.n_dofs(),
               model.matrices.stiffness.nonZeros(), model.matrices.mass.nonZeros(), clock.lap());
  model.interfaces = build_interfaces(model.mesh, spec.interfaces);
  model.coupling = build_coupling(model.mesh, model.interfaces);
  model.mass = mass_properties(model.mesh.nodes, model.matrices.mass);
  model.quality = element_quality(model.mesh);
  return model;
}

}  // namespace shimmy::mesh
