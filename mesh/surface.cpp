#include "mesh/surface.h"

#include "io/atomic_output.h"
#include "io/error.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <tuple>

namespace shimmy::mesh {

TriangleSurface read_surface(const std::filesystem::path& path, double length_scale) {
  if (const std::string why = io::not_an_input_file(path); !why.empty())
    throw input_error("{}: {} (expected a surface mesh file)", path.string(), why);
  io::note_input(path);
  Assimp::Importer importer;
  // Pre-transform bakes node transforms into vertices; no normal or attribute processing,
  // so vertices split only by per-face attributes are welded below by position.
  const aiScene* scene = importer.ReadFile(path.string(), aiProcess_Triangulate | aiProcess_PreTransformVertices);
  if (scene == nullptr) {
    throw input_error("{}: cannot read surface mesh: {}", path.string(), importer.GetErrorString());
  }
  TriangleSurface surface;
  surface.source = path.string();
  Index n_vertices = 0;
  Index n_triangles = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    n_vertices += mesh->mNumVertices;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) n_triangles += mesh->mFaces[f].mNumIndices == 3 ? 1 : 0;
  }
  if (n_triangles == 0) throw input_error("{}: the file holds no triangles (expected a closed surface)", path.string());
  surface.vertices.resize(3, n_vertices);
  surface.triangles.resize(3, n_triangles);
  Index v0 = 0;
  Index t = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      const Vector3 x = length_scale * Vector3(p.x, p.y, p.z);
      // A NaN would weld with every vertex (its snapped key is undefined) and a coordinate of
      // 1e200 makes the enclosed volume inf - inf: both give another solid, or a mesher that
      // never ends, rather than an error.
      if (!x.allFinite() || x.cwiseAbs().maxCoeff() > k_max_coordinate)
        throw input_error(
            "{}: vertex {} of mesh {} is at ({:g}, {:g}, {:g}) m: expected finite coordinates within {:g} m of the "
            "origin (check the file and geometry.unit)",
            path.string(), v + 1, m + 1, x[0], x[1], x[2], k_max_coordinate);
      surface.vertices.col(v0 + v) = x;
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no volume
      surface.triangles.col(t++) << v0 + face.mIndices[0], v0 + face.mIndices[1], v0 + face.mIndices[2];
    }
    v0 += mesh->mNumVertices;
  }
  const Vector3 extent = surface.vertices.rowwise().maxCoeff() - surface.vertices.rowwise().minCoeff();
  // The readers hold coordinates in single precision (assimp's ai_real, and binary STL's
  // own format): 2^-24 of the coordinate. A 20 mm bar 8 km from the origin came out 4.6 %
  // light (its nodes on a grid of 0.5 mm), with exit code 0; near the origin the rounding is
  // 1e-7 of the part. Refused where it reaches 1e-4 of the part's smallest extent (a 20 mm
  // link at 34 m; a flat surface is left to the closed-surface check).
  const double farthest = surface.vertices.cwiseAbs().maxCoeff();
  const double resolution = std::ldexp(farthest, -24);
  const double smallest = extent.minCoeff();
  if (smallest > 0.0 && resolution > 1e-4 * smallest)
    throw input_error(
        "{}: its vertices reach {:g} m from the origin, where the surface readers' single precision resolves "
        "only {:.3g} m, {:.2g} of the part's smallest extent ({:g} m): the mesh would not be the part's; "
        "expected a geometry near the origin, to within {:g} m (move it there: the model file places the body)",
        path.string(), farthest, resolution, resolution / smallest, smallest, smallest * 1e-4 * std::ldexp(1.0, 24));
  const double diagonal = extent.norm();
  weld_vertices(surface, 1e-9 * diagonal);
  return surface;
}

Index weld_vertices(TriangleSurface& surface, double tolerance) {
  const Index n = surface.vertices.cols();
  // Sort vertices lexicographically on snapped coordinates, then merge runs.
  const double h = tolerance > 0.0 ? tolerance : 1e-300;
  std::vector<Index> order(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  auto key = [&](Index i) {
    return std::array<long long, 3>{std::llround(surface.vertices(0, i) / h), std::llround(surface.vertices(1, i) / h),
                                    std::llround(surface.vertices(2, i) / h)};
  };
  std::sort(order.begin(), order.end(), [&](Index a, Index b) { return key(a) < key(b); });
  std::vector<Index> new_index(static_cast<std::size_t>(n));
  Points merged(3, n);
  Index m = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (k == 0 || key(order[k]) != key(order[k - 1])) merged.col(m++) = surface.vertices.col(order[k]);
    new_index[static_cast<std::size_t>(order[k])] = m - 1;
  }
  surface.vertices = merged.leftCols(m);
  Index kept = 0;
  for (Index t = 0; t < surface.triangles.cols(); ++t) {
    Eigen::Matrix<Index, 3, 1> tri;
    for (int c = 0; c < 3; ++c) tri[c] = new_index[static_cast<std::size_t>(surface.triangles(c, t))];
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
    surface.triangles.col(kept++) = tri;
  }
  const Index dropped = surface.triangles.cols() - kept;
  surface.triangles.conservativeResize(3, kept);
  return dropped;
}

SurfaceReport check_surface(const TriangleSurface& surface) {
  SurfaceReport report;
  const auto& v = surface.vertices;
  struct Edge {
    Index lo, hi;
    bool forward;  // lo -> hi in the triangle's orientation
    Index triangle;
  };
  std::vector<Edge> edges;
  edges.reserve(static_cast<std::size_t>(3 * surface.n_triangles()));
  double max_area = 0.0;
  std::vector<double> areas(static_cast<std::size_t>(surface.n_triangles()));
  for (Index t = 0; t < surface.n_triangles(); ++t) {
    const Vector3 a = v.col(surface.triangles(0, t));
    const Vector3 b = v.col(surface.triangles(1, t));
    const Vector3 c = v.col(surface.triangles(2, t));
    const double area = 0.5 * (b - a).cross(c - a).norm();
    areas[static_cast<std::size_t>(t)] = area;
    max_area = std::max(max_area, area);
    report.area += area;
    report.signed_volume += a.dot(b.cross(c)) / 6.0;
    for (int k = 0; k < 3; ++k) {
      const Index p = surface.triangles(k, t);
      const Index q = surface.triangles((k + 1) % 3, t);
      edges.push_back({std::min(p, q), std::max(p, q), p < q, t});
    }
  }
  for (Index t = 0; t < surface.n_triangles(); ++t) {
    if (areas[static_cast<std::size_t>(t)] <= 1e-12 * max_area) {
      if (report.first_problem.empty()) {
        const Vector3 a = v.col(surface.triangles(0, t));
        report.first_problem =
            fmt::format("triangle {} has zero area (at {:.6g}, {:.6g}, {:.6g})", t, a[0], a[1], a[2]);
      }
      ++report.n_degenerate;
    }
  }
  std::sort(edges.begin(), edges.end(),
            [](const Edge& a, const Edge& b) { return std::tie(a.lo, a.hi) < std::tie(b.lo, b.hi); });
  auto describe = [&](const Edge& e, const char* what) {
    const Vector3 a = v.col(e.lo);
    const Vector3 b = v.col(e.hi);
    return fmt::format("edge from ({:.6g}, {:.6g}, {:.6g}) to ({:.6g}, {:.6g}, {:.6g}) {}", a[0], a[1], a[2], b[0],
                       b[1], b[2], what);
  };
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i + 1;
    while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
    const std::size_t count = j - i;
    if (count == 1) {
      if (report.n_boundary_edges++ == 0 && report.first_problem.empty()) {
        report.first_problem = describe(edges[i], "belongs to one triangle only (a hole)");
      }
    } else if (count > 2) {
      if (report.n_nonmanifold_edges++ == 0 && report.first_problem.empty()) {
        report.first_problem = describe(edges[i], fmt::format("is shared by {} triangles", count).c_str());
      }
    } else if (edges[i].forward == edges[i + 1].forward) {
      if (report.n_misoriented_edges++ == 0 && report.first_problem.empty()) {
        report.first_problem = describe(edges[i], "has neighbouring triangles of opposite orientation");
      }
    }
    i = j;
  }
  return report;
}

TriangleSurface box_surface(const Vector3& size) {
  TriangleSurface s;
  s.vertices.resize(3, 8);
  for (int i = 0; i < 8; ++i)
    s.vertices.col(i) = Vector3((i & 1) * size[0], ((i >> 1) & 1) * size[1], ((i >> 2) & 1) * size[2]);
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  s.triangles.resize(3, 12);
  for (int q = 0; q < 6; ++q) {
    s.triangles.col(2 * q) << quads[q][0], quads[q][1], quads[q][2];
    s.triangles.col(2 * q + 1) << quads[q][0], quads[q][2], quads[q][3];
  }
  s.source = "box";
  return s;
}

namespace {
/// The signed volumes of the surface's shells (its vertex-connected sets of triangles),
/// with each shell's triangle count, largest |volume| first.
std::vector<std::pair<double, Index>> shell_volumes(const TriangleSurface& surface) {
  const Index n_v = surface.vertices.cols();
  std::vector<Index> parent(static_cast<std::size_t>(n_v));
  std::iota(parent.begin(), parent.end(), Index{0});
  auto root = [&](Index i) {
    while (parent[static_cast<std::size_t>(i)] != i)
      i = parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    return i;
  };
  for (Index t = 0; t < surface.n_triangles(); ++t)
    for (int k = 1; k < 3; ++k) {
      const Index a = root(surface.triangles(0, t)), b = root(surface.triangles(k, t));
      if (a != b) parent[static_cast<std::size_t>(b)] = a;
    }
  std::map<Index, std::pair<double, Index>> shells;
  for (Index t = 0; t < surface.n_triangles(); ++t) {
    const Vector3 a = surface.vertices.col(surface.triangles(0, t));
    const Vector3 b = surface.vertices.col(surface.triangles(1, t));
    const Vector3 c = surface.vertices.col(surface.triangles(2, t));
    auto& shell = shells[root(surface.triangles(0, t))];
    shell.first += a.dot(b.cross(c)) / 6.0;
    ++shell.second;
  }
  std::vector<std::pair<double, Index>> out;
  for (const auto& [r, shell] : shells) out.push_back(shell);
  std::sort(out.begin(), out.end(), [](const auto& l, const auto& r) { return std::abs(l.first) > std::abs(r.first); });
  return out;
}
}  // namespace

SurfaceReport require_closed_surface(TriangleSurface& surface) {
  SurfaceReport report = check_surface(surface);
  if (!report.closed()) {
    throw input_error(
        "{}: the surface is not a closed, consistently oriented 2-manifold, so it does not bound a solid: "
        "{} open edges, {} non-manifold edges, {} misoriented edges, {} degenerate triangles; first: {}",
        surface.source, report.n_boundary_edges, report.n_nonmanifold_edges, report.n_misoriented_edges,
        report.n_degenerate, report.first_problem);
  }
  if (std::abs(report.signed_volume) <= 1e-12 * std::pow(report.area, 1.5)) {
    throw input_error("{}: the closed surface encloses no volume", surface.source);
  }
  // Several shells: one solid with cavities, each cavity's triangles facing into it (the
  // opposite orientation of the outer shell's). A second shell of the outer one's
  // orientation is a second solid, inside the first or beside it: Gmsh meshed a solid
  // inside a solid as a cavity (the mass of a hollow part, with a volume that did not
  // match the surface's).
  if (const auto shells = shell_volumes(surface); shells.size() > 1) {
    for (std::size_t k = 1; k < shells.size(); ++k)
      if (shells[k].first * shells[0].first > 0.0)
        throw input_error(
            "{}: the surface has {} shells, and shell {} ({} triangles, {:.4g} m^3) is oriented as the outer one "
            "({} triangles, {:.4g} m^3): a second solid, inside or beside the first; expected one solid per part, "
            "with any cavity's triangles facing into the cavity",
            surface.source, shells.size(), k + 1, shells[k].second, std::abs(shells[k].first), shells[0].second,
            std::abs(shells[0].first));
  }
  if (report.signed_volume < 0.0) {
    // Consistent but inward normals: flip every triangle.
    surface.triangles.row(1).swap(surface.triangles.row(2));
    report.signed_volume = -report.signed_volume;
  }
  return report;
}

}  // namespace shimmy::mesh
