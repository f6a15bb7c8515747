// Plain triangle meshes for garments (torch-free): edges, area-uniform surface
// sampling. Arrays are flat: vertices V*3 float (metres), faces F*3 int32 (0-based).
// TriMesh and its OBJ I/O: core/io/obj.h.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/io/obj.h"

namespace pd {

// Unique undirected edges (E*2, i < j), sorted.
std::vector<int32_t> mesh_edges(const std::vector<int32_t>& faces);

// n points (n*3) uniform on the surface with vertices `positions` (V*3) and
// `faces`: triangles chosen by area, uniform barycentric inside. Deterministic
// for a seed. Degenerate meshes (zero area) give the vertex centroid.
std::vector<float> sample_surface(const std::vector<float>& positions, const std::vector<int32_t>& faces, int n,
                                  uint64_t seed);

// Where sample_surface's points lie: per point its face and barycentric (s, t), the point being
// a + s (b - a) + t (c - a). surface_points puts the same sites on another drape of the same mesh
// (same faces): two drapes compared at corresponding surface points, free of sampling noise.
// A zero-area mesh gives no sites and `degenerate_points` centroid points.
struct SurfaceSites {
  std::vector<int32_t> face;
  std::vector<double> s, t;
  int degenerate_points = 0;
};
SurfaceSites sample_surface_sites(const std::vector<float>& positions, const std::vector<int32_t>& faces, int n,
                                  uint64_t seed);
std::vector<float> surface_points(const std::vector<float>& positions, const std::vector<int32_t>& faces,
                                  const SurfaceSites& sites);

// Sum of triangle areas (m^2).
double mesh_area(const std::vector<float>& positions, const std::vector<int32_t>& faces);

}  // namespace pd
