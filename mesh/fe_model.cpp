#include "mesh/fe_model.h"

#include "io/error.h"
#include "mesh/element_kernels.h"
#include "mesh/inp_reader.h"
#include "mesh/surface.h"
#include "mesh/tet_mesher.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

namespace shimmy::mesh {
namespace {

class Stopwatch {
 public:
  double lap() {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    return s;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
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
      options.enclosed_volume = report.signed_volume;  // checked above: the estimate needs no second pass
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
      // The part file's material and interfaces make the model; the deck's own cards for
      // them are said to go unused (they had been dropped without a word).
      if (deck.youngs_modulus || deck.density)
        spdlog::warn(
            "{}: the deck's *ELASTIC / *DENSITY ({}{}, in the deck's units) are not used: the part file's [material] "
            "is (E = {:g} Pa, nu = {:g}, rho = {:g} kg/m^3)",
            spec.geometry.string(),
            deck.youngs_modulus ? fmt::format("E = {:g}, nu = {:g}", *deck.youngs_modulus, *deck.poisson_ratio) : "",
            deck.density ? fmt::format("{}rho = {:g}", deck.youngs_modulus ? ", " : "", *deck.density) : "",
            spec.material.youngs_modulus, spec.material.poisson_ratio, spec.material.density);
      if (!deck.boundaries.empty())
        spdlog::warn(
            "{}: the deck's {} *BOUNDARY line{} not used: the part file's interfaces define the boundary (a "
            "Craig-Bampton set is reduced with its interfaces free, and the multibody model holds them)",
            spec.geometry.string(), deck.boundaries.size(), deck.boundaries.size() == 1 ? " is" : "s are");
      mesh = std::move(deck.mesh);
      mesh.nodes *= spec.length_scale;
      break;
    }
  }
  // One pass over the elements, each refused with its label:
  // - an element listed twice (under two labels) counts its mass and stiffness twice;
  // - a collapsed element (a hexahedron with two corners on one node, used as a wedge) has a
  //   mapping that is singular on the collapsed edge and a quality of 0;
  // - a hexahedron whose det J is not positive at a corner is folded or inverted there, even
  //   where det J is positive at every integration point (it passed, with another mass).
  std::map<std::vector<Index>, std::pair<const ElementBlock*, Index>> seen;
  auto label = [](const ElementBlock& block, Index e) {
    return block.ids.empty() ? e + 1 : block.ids[static_cast<std::size_t>(e)];
  };
  for (const auto& block : mesh.blocks) {
    for (Index e = 0; e < block.size(); ++e) {
      std::vector<Index> nodes(block.connectivity.col(e).begin(), block.connectivity.col(e).end());
      std::sort(nodes.begin(), nodes.end());
      if (const auto [at, fresh] = seen.emplace(nodes, std::pair(&block, e)); !fresh)
        throw input_error(
            "{}: elements {} and {} ({}) have the same nodes: an element listed twice (its mass and stiffness "
            "would count twice); expected each element once",
            spec.geometry.string(), label(*at->second.first, at->second.second), label(block, e),
            element_name(block.type));
      if (const auto twice = std::adjacent_find(nodes.begin(), nodes.end()); twice != nodes.end())
        throw input_error(
            "{}: element {} ({}) lists node {} twice: a collapsed element (singular mapping, quality "
            "0); mesh the region with proper elements",
            spec.geometry.string(), label(block, e), element_name(block.type), mesh.node_label(*twice));
      if (is_tetrahedron(block.type)) continue;
      for (const auto& t : detail::k_hex_corner_tets) {
        const auto p = [&](int k) { return Vector3(mesh.nodes.col(block.connectivity(t[k], e))); };
        const double det = (p(1) - p(0)).cross(p(2) - p(0)).dot(p(3) - p(0)) / 8.0;
        if (!(det > 0.0))
          throw input_error(
              "{}: element {} ({}) is twisted or inverted at its node {}: det J = {:.3e} there; expected a positive "
              "det J at every corner (check the element's node order)",
              spec.geometry.string(), label(block, e), element_name(block.type),
              mesh.node_label(block.connectivity(t[0], e)), det);
      }
    }
  }
  remove_unreferenced_nodes(mesh);
  // Coordinates an element can be computed from: finite, and below k_max_coordinate (a
  // part of a landing gear; a size in the wrong unit, or a damaged deck, gives 1e308 and a
  // mass of inf or NaN kg otherwise). Surfaces are checked as read, before meshing.
  for (Index i = 0; i < mesh.n_nodes(); ++i) {
    const double largest = mesh.nodes.col(i).cwiseAbs().maxCoeff();
    if (!(largest <= k_max_coordinate)) {
      throw input_error(
          "{}: node {} is at ({:.6g}, {:.6g}, {:.6g}) m: expected finite coordinates below {:g} m (check "
          "the geometry's unit)",
          spec.geometry.string(), mesh.node_label(i), mesh.nodes(0, i), mesh.nodes(1, i), mesh.nodes(2, i),
          k_max_coordinate);
    }
  }
  // Nodes that coincide without being one node: an unmerged seam (volumes meshed apart,
  // a deck's duplicated nodes, a crack). Its elements share no node across it, so the part
  // is softer than the solid it models (a seam through part of a section lowered a bar's
  // first mode by 40 %, with exit code 0), or comes apart. Within a millionth of the part's
  // size: decks print 6 to 9 digits, and no element of a sound mesh is that small.
  if (mesh.n_nodes() > 1) {
    const double size = (mesh.nodes.rowwise().maxCoeff() - mesh.nodes.rowwise().minCoeff()).norm();
    if (const CoincidentNodes seam = coincident_nodes(mesh, 1e-6 * size); seam.pairs > 0) {
      const auto at = mesh.nodes.col(seam.first);
      throw input_error(
          "{}: nodes {} and {} are {:.3g} m apart, at ({:.6g}, {:.6g}, {:.6g}) m{}: coincident nodes that are not "
          "merged (an unmerged seam or crack: the elements on either side share no node there, and the part is "
          "softer than the solid, or comes apart); expected one node at each point of the solid (merge coincident "
          "nodes in the mesher, e.g. Gmsh's Coherence)",
          spec.geometry.string(), mesh.node_label(seam.first), mesh.node_label(seam.second), seam.distance, at[0],
          at[1], at[2], seam.pairs > 1 ? fmt::format(" (and {} more such pairs)", seam.pairs - 1) : "");
    }
  }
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
  // One solid: a piece that neither a shared node nor a rigid (rbe2) patch joins to the
  // rest moves free of it, six rigid-body motions more than a body has (the reduction
  // failed on them, saying only that it found no six). An rbe3 patch does not join: it
  // ties the master to the patch's mean motion, not the pieces to each other; nor does an
  // rbe2 patch that touches a piece at one node or along a line (it turns about them).
  {
    std::vector<std::vector<Index>> rigid;
    for (const auto& i : model.interfaces)
      if (i.spec.coupling == Coupling::rbe2) rigid.push_back(i.nodes);
    if (const std::vector<MeshPiece> pieces = connected_pieces(model.mesh, rigid); pieces.size() > 1) {
      std::vector<Index> sizes;
      for (const auto& piece : pieces) sizes.push_back(piece.elements);
      const auto at = model.mesh.nodes.col(pieces[1].node);
      throw input_error(
          "{}: the mesh is {} separate pieces ({} elements), joined neither by shared nodes nor by an rbe2 "
          "interface that holds each (at three or more of its nodes, not on one line); the second holds node {} at "
          "({:.6g}, {:.6g}, {:.6g}) m: each piece would move or turn free of the others; expected one connected "
          "solid (mesh each piece as a part of its own, or tie the pieces with an rbe2 interface)",
          spec.geometry.string(), pieces.size(), fmt::join(sizes, ", "), model.mesh.node_label(pieces[1].node), at[0],
          at[1], at[2]);
    }
  }
  model.coupling = build_coupling(model.mesh, model.interfaces);
  model.mass = mass_properties(model.mesh.nodes, model.matrices.mass);
  if (!(std::isfinite(model.mass.mass) && model.mass.mass > 0.0)) {
    throw input_error(
        "{}: the part's mass comes out as {} kg: expected a positive finite mass (check the mesh and "
        "the material)",
        spec.geometry.string(), model.mass.mass);
  }
  model.quality = element_quality(model.mesh);
  return model;
}

}  // namespace shimmy::mesh
