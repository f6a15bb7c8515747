// Density trim and the reconstruction pipeline (see outfit_mesh.h); the CGAL part is
// poisson_cgal.cpp, a library of its own (pd_export_poisson).
#include "core/export/outfit_mesh.h"

#include <cmath>

#include "core/export/point_normals.h"
#include "core/util/error.h"

namespace pd {

TriMesh trim_far_triangles(const TriMesh& mesh, const std::vector<float>& points, double max_distance) {
  if (points.empty()) throw_error("mesh trim", "no points to trim against");
  PointIndex index(points);
  const float limit2 = float(max_distance * max_distance);
  std::vector<int32_t> kept;
  kept.reserve(mesh.faces.size());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    float c[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) c[d] += mesh.vertices[3 * size_t(mesh.faces[3 * f + k]) + d] / 3.0f;
    if (index.nearest_dist2(c) <= limit2)
      for (int k = 0; k < 3; ++k) kept.push_back(mesh.faces[3 * f + k]);
  }
  std::vector<int32_t> remap(mesh.num_vertices(), -1);
  for (int32_t v : kept) remap[v] = 0;
  TriMesh out;
  int32_t next = 0;
  for (int v = 0; v < mesh.num_vertices(); ++v)
    if (remap[v] == 0) {
      remap[v] = next++;
      for (int d = 0; d < 3; ++d) out.vertices.push_back(mesh.vertices[3 * size_t(v) + d]);
    }
  out.faces.reserve(kept.size());
  for (int32_t v : kept) out.faces.push_back(remap[v]);
  return out;
}

TriMesh reconstruct_outfit_mesh(const std::vector<float>& points, const std::vector<float>& normals,
                                const OutfitMeshOptions& o) {
  if (points.size() < 3 * 16) throw_error("mesh reconstruction", "at least 16 points are needed");
  const double spacing = mean_spacing(points, o.spacing_neighbours);
  if (!(spacing > 0)) throw_error("mesh reconstruction", "the points are all at one place");
  const std::vector<float> n = normals.empty() ? estimate_normals(points, o.normal_neighbours) : normals;
  TriMesh closed = poisson_reconstruct(points, n, spacing, o);
  return trim_far_triangles(closed, points, o.trim_spacings * spacing);
}

}  // namespace pd
