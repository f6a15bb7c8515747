// Poisson surface reconstruction through CGAL (see outfit_mesh.h). The only translation unit
// that includes CGAL (heavy to compile: built as its own library, one job at a time).
#include "core/export/outfit_mesh.h"

#include <cmath>
#include <utility>

#include "core/util/error.h"

#ifdef PD_EXPORT_HAVE_CGAL
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/poisson_surface_reconstruction.h>
#include <CGAL/property_map.h>
#endif

namespace pd {

#ifdef PD_EXPORT_HAVE_CGAL

bool poisson_available() { return true; }

TriMesh poisson_reconstruct(const std::vector<float>& points, const std::vector<float>& normals, double spacing,
                            const OutfitMeshOptions& o) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = Kernel::Point_3;
  using Vector = Kernel::Vector_3;
  using PointWithNormal = std::pair<Point, Vector>;
  if (normals.size() != points.size()) throw_error("poisson", "normals must be N*3 like the points");
  std::vector<PointWithNormal> pwn;
  pwn.reserve(points.size() / 3);
  for (size_t i = 0; i < points.size() / 3; ++i)
    pwn.emplace_back(Point(points[3 * i], points[3 * i + 1], points[3 * i + 2]),
                     Vector(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]));
  CGAL::Surface_mesh<Point> sm;
  bool ok = false;
  try {
    ok = CGAL::poisson_surface_reconstruction_delaunay(
        pwn.begin(), pwn.end(), CGAL::First_of_pair_property_map<PointWithNormal>(),
        CGAL::Second_of_pair_property_map<PointWithNormal>(), sm, spacing, o.mesher_angle_deg,
        o.mesher_radius_spacings, o.mesher_distance_spacings);
  } catch (const std::exception& e) {
    throw_error("poisson", std::string("CGAL failed: ") + e.what());
  }
  if (!ok || sm.number_of_faces() == 0) throw_error("poisson", "the reconstruction found no surface");
  TriMesh mesh;
  std::vector<int32_t> index(sm.number_of_vertices() + sm.number_of_removed_vertices(), -1);
  int32_t next = 0;
  for (auto v : sm.vertices()) {
    const Point& p = sm.point(v);
    index[size_t(v)] = next++;
    mesh.vertices.push_back(float(p.x()));
    mesh.vertices.push_back(float(p.y()));
    mesh.vertices.push_back(float(p.z()));
  }
  for (auto f : sm.faces()) {
    int32_t ids[3], k = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      if (k < 3) ids[k] = index[size_t(v)];
      ++k;
    }
    if (k != 3) continue;  // the mesher makes triangles only
    mesh.faces.insert(mesh.faces.end(), ids, ids + 3);
  }
  for (float x : mesh.vertices)
    if (!std::isfinite(x)) throw_error("poisson", "the reconstruction produced a non-finite vertex");
  return mesh;
}

#else

bool poisson_available() { return false; }

TriMesh poisson_reconstruct(const std::vector<float>&, const std::vector<float>&, double, const OutfitMeshOptions&) {
  throw_error("mesh reconstruction", "this build has no CGAL (install libcgal-dev: packaging/setup-deps.sh)");
}

#endif

}  // namespace pd
