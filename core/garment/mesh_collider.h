// Closest-point queries against a deforming closed triangle mesh (the posed
// body): a uniform grid of triangles rebuilt per frame, exact point-triangle
// distances, and the sign from angle-weighted pseudo-normals (inside < 0).
// Plain C++; positions V*3 float (metres), faces F*3 int32.
#pragma once
#include <cstdint>
#include <vector>

namespace pd {

struct SurfaceHit {
  int tri = -1;
  float bary[3] = {0, 0, 0};  // closest point = sum bary[k] * v[face[tri][k]]
  float point[3] = {0, 0, 0};
  float normal[3] = {0, 0, 0};  // unit, outward: gradient of the signed distance at the query
  float signed_dist = 0;        // < 0 inside the mesh
};

class MeshCollider {
 public:
  // Rebuilds for new positions (faces may change between calls). Queries find
  // the surface only within `radius` of the query point.
  void build(const float* positions, int num_vertices, const std::vector<int32_t>& faces, float radius);
  // Same, keeping only triangles within `radius` of the box [lo, hi] (queries
  // outside that box find nothing).
  void build(const float* positions, int num_vertices, const std::vector<int32_t>& faces, float radius,
             const float lo[3], const float hi[3]);
  bool closest(const float p[3], SurfaceHit& hit) const;  // false when nothing within radius
  float radius() const { return radius_; }
  const std::vector<float>& positions() const { return pos_; }
  const std::vector<int32_t>& faces() const { return faces_; }

 private:
  std::vector<float> pos_;
  std::vector<int32_t> faces_;
  std::vector<float> face_n_, vert_n_, edge_n_;  // pseudo-normals (not normalised for edges/vertices)
  std::vector<int32_t> face_edges_;              // F*3 edge ids (edge k: vertices k, k+1)
  float radius_ = 0.02f, cell_ = 0.02f;
  float origin_[3] = {0, 0, 0};
  int dims_[3] = {0, 0, 0};
  std::vector<int32_t> cell_start_, cell_tris_, fill_, active_;
};

// Closest point on triangle (a,b,c) to p: returns squared distance, barycentrics,
// and the feature: 0 = face interior, 1..3 = vertex a/b/c, 4..6 = edge ab/bc/ca.
float closest_point_triangle(const float* p, const float* a, const float* b, const float* c, float bary[3],
                             int& feature);

}  // namespace pd
