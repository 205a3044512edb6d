#include "mesh/tet_mesher.h"

#include "io/atomic_output.h"
#include "io/error.h"
#include "mesh/gmsh_session.h"
#include "mesh/msh_check.h"

#include <gmsh.h>

#include <spdlog/spdlog.h>
#include <cmath>
#include <numbers>

namespace shimmy::mesh {
namespace {

void generate_volume(const TriangleSurface& surface, const TetMeshOptions& options) {
  gmsh::model::add("shimmy_part");
  const int tag = gmsh::model::addDiscreteEntity(2);
  std::vector<std::size_t> node_tags(static_cast<std::size_t>(surface.vertices.cols()));
  std::vector<double> coords(static_cast<std::size_t>(3 * surface.vertices.cols()));
  for (Index i = 0; i < surface.vertices.cols(); ++i) {
    node_tags[static_cast<std::size_t>(i)] = static_cast<std::size_t>(i + 1);
    for (int c = 0; c < 3; ++c) coords[static_cast<std::size_t>(3 * i + c)] = surface.vertices(c, i);
  }
  gmsh::model::mesh::addNodes(2, tag, node_tags, coords);
  std::vector<std::size_t> tri_nodes(static_cast<std::size_t>(3 * surface.n_triangles()));
  for (Index t = 0; t < surface.n_triangles(); ++t) {
    for (int c = 0; c < 3; ++c) {
      tri_nodes[static_cast<std::size_t>(3 * t + c)] = static_cast<std::size_t>(surface.triangles(c, t) + 1);
    }
  }
  gmsh::model::mesh::addElementsByType(tag, 2, {}, tri_nodes);

  if (options.remesh_surface) {
    const double angle = options.feature_angle * std::numbers::pi / 180.0;
    gmsh::model::mesh::classifySurfaces(angle, true, true, std::numbers::pi);
    gmsh::model::mesh::createGeometry();
  }
  gmsh::vectorpair surfaces;
  gmsh::model::getEntities(surfaces, 2);
  std::vector<int> surface_tags;
  for (const auto& [dim, t] : surfaces) surface_tags.push_back(t);
  const int loop = gmsh::model::geo::addSurfaceLoop(surface_tags);
  gmsh::model::geo::addVolume({loop});
  gmsh::model::geo::synchronize();

  gmsh::option::setNumber("Mesh.MeshSizeMax", options.size);
  if (options.min_size > 0.0) gmsh::option::setNumber("Mesh.MeshSizeMin", options.min_size);
  gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
  gmsh::option::setNumber("Mesh.Algorithm", 6);    // Frontal-Delaunay surfaces
  gmsh::option::setNumber("Mesh.Algorithm3D", 1);  // Delaunay volumes
  gmsh::option::setNumber("Mesh.Optimize", 1);
  gmsh::option::setNumber("Mesh.ElementOrder", options.order);
  gmsh::option::setNumber("Mesh.SecondOrderLinear", options.curved ? 0 : 1);
  gmsh::option::setNumber("General.NumThreads", options.threads);
  gmsh::model::mesh::generate(3);
}

}  // namespace

double estimated_tetrahedra(double volume, double size) {
  return std::abs(volume) / (size * size * size / (6.0 * std::numbers::sqrt2));
}

void check_element_estimate(const std::string& source, double volume, const TetMeshOptions& options) {
  const double estimate = estimated_tetrahedra(volume, options.size);
  if (!(estimate <= static_cast<double>(options.max_elements))) {  // NaN too (an inf - inf volume)
    throw input_error(
        "{}: mesh size {:.4g} m would fill the enclosed volume {:.4g} m^3 with about {:.3g} tetrahedra, above the "
        "limit of {} (mesh.max_elements): check the size and the geometry's unit, or raise mesh.max_elements",
        source, options.size, volume, estimate, options.max_elements);
  }
}

VolumeMesh tetrahedralize(const TriangleSurface& surface, const TetMeshOptions& options) {
  if (!(options.size > 0.0) || !std::isfinite(options.size)) {
    throw input_error("{}: mesh size must be a positive length, got {}", surface.source, options.size);
  }
  if (options.order != 1 && options.order != 2) throw input_error("{}: element order must be 1 or 2", surface.source);
  check_element_estimate(surface.source,
                         options.enclosed_volume > 0.0 ? options.enclosed_volume : check_surface(surface).signed_volume,
                         options);
  GmshSession session(options.verbose);
  try {
    generate_volume(surface, options);
  } catch (const InputError&) {
    throw;
  } catch (...) {
    throw input_error(
        "{}: Gmsh could not mesh the volume ({}). Check the surface for self-intersections, or try "
        "a smaller mesh size or remesh_surface = false",
        surface.source, gmsh_last_error());
  }
  VolumeMesh mesh = volume_mesh_from_gmsh_model(surface.source);
  mesh.node_sets.clear();
  return mesh;
}

VolumeMesh read_msh(const std::filesystem::path& path, bool verbose) {
  if (const std::string why = io::not_an_input_file(path); !why.empty())
    throw input_error("{}: {} (expected a volume mesh file)", path.string(), why);
  io::note_input(path);
  check_msh_structure(path);  // Gmsh's reader trusts the file's counts and node references
  GmshSession session(verbose);
  try {
    gmsh::open(path.string());
  } catch (...) {
    throw input_error("{}: Gmsh cannot read this file as a mesh: {}", path.string(), gmsh_last_error());
  }
  return volume_mesh_from_gmsh_model(path.string());
}

}  // namespace shimmy::mesh
