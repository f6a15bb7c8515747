#include "core/garment/mesh_collider.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pd {
namespace {

inline void sub(const float* a, const float* b, float* o) {
  o[0] = a[0] - b[0];
  o[1] = a[1] - b[1];
  o[2] = a[2] - b[2];
}
inline float dot(const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline void cross(const float* a, const float* b, float* o) {
  o[0] = a[1] * b[2] - a[2] * b[1];
  o[1] = a[2] * b[0] - a[0] * b[2];
  o[2] = a[0] * b[1] - a[1] * b[0];
}

}  // namespace

float closest_point_triangle(const float* p, const float* a, const float* b, const float* c, float bary[3],
                             int& feature) {
  float ab[3], ac[3], ap[3];
  sub(b, a, ab);
  sub(c, a, ac);
  sub(p, a, ap);
  float d1 = dot(ab, ap), d2 = dot(ac, ap);
  auto finish = [&](float u, float v, float w) {
    bary[0] = u;
    bary[1] = v;
    bary[2] = w;
    float q[3];
    for (int k = 0; k < 3; ++k) q[k] = u * a[k] + v * b[k] + w * c[k] - p[k];
    return dot(q, q);
  };
  if (d1 <= 0 && d2 <= 0) {
    feature = 1;
    return finish(1, 0, 0);
  }
  float bp[3];
  sub(p, b, bp);
  float d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) {
    feature = 2;
    return finish(0, 1, 0);
  }
  float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    float v = d1 / (d1 - d3);
    feature = 4;
    return finish(1 - v, v, 0);
  }
  float cp[3];
  sub(p, c, cp);
  float d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) {
    feature = 3;
    return finish(0, 0, 1);
  }
  float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    float w = d2 / (d2 - d6);
    feature = 6;
    return finish(1 - w, 0, w);
  }
  float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    float w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    feature = 5;
    return finish(0, 1 - w, w);
  }
  float denom = 1.0f / (va + vb + vc);
  float v = vb * denom, w = vc * denom;
  feature = 0;
  return finish(1 - v - w, v, w);
}

void MeshCollider::build(const float* positions, int nv, const std::vector<int32_t>& faces, float radius) {
  const float big = std::numeric_limits<float>::max();
  const float lo[3] = {-big, -big, -big}, hi[3] = {big, big, big};
  build(positions, nv, faces, radius, lo, hi);
}

void MeshCollider::build(const float* positions, int nv, const std::vector<int32_t>& faces, float radius,
                         const float roi_lo[3], const float roi_hi[3]) {
  const bool same_faces = faces_ == faces;
  pos_.assign(positions, positions + 3 * static_cast<size_t>(nv));
  const int nf = static_cast<int>(faces.size() / 3);
  if (!same_faces) {
    faces_ = faces;
    // Edge ids per triangle side.
    std::vector<std::pair<int64_t, int>> keys;
    keys.reserve(3 * nf);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) {
        int64_t a = faces[3 * f + k], b = faces[3 * f + (k + 1) % 3];
        if (a > b) std::swap(a, b);
        keys.push_back({(a << 32) | b, 3 * f + k});
      }
    std::sort(keys.begin(), keys.end());
    face_edges_.assign(3 * nf, 0);
    int id = -1;
    for (size_t i = 0; i < keys.size(); ++i) {
      if (i == 0 || keys[i].first != keys[i - 1].first) ++id;
      face_edges_[keys[i].second] = id;
    }
    edge_n_.assign(3 * static_cast<size_t>(id + 1), 0.f);
  }
  radius_ = radius;
  cell_ = std::max(radius, 0.005f);

  // Triangles near the region of interest.
  active_.clear();
  for (int f = 0; f < nf; ++f) {
    const int* idx = &faces_[3 * f];
    bool keep = true;
    for (int k = 0; k < 3 && keep; ++k) {
      float mn = std::min({pos_[3 * idx[0] + k], pos_[3 * idx[1] + k], pos_[3 * idx[2] + k]});
      float mx = std::max({pos_[3 * idx[0] + k], pos_[3 * idx[1] + k], pos_[3 * idx[2] + k]});
      keep = mx + radius_ >= roi_lo[k] && mn - radius_ <= roi_hi[k];
    }
    if (keep) active_.push_back(f);
  }
  // Pseudo-normals (of the kept triangles; a vertex/edge normal is complete
  // wherever a query can reach it).
  face_n_.assign(3 * static_cast<size_t>(nf), 0.f);
  vert_n_.assign(3 * static_cast<size_t>(nv), 0.f);
  std::fill(edge_n_.begin(), edge_n_.end(), 0.f);
  for (int f : active_) {
    const int* idx = &faces_[3 * f];
    const float* v[3] = {&pos_[3 * idx[0]], &pos_[3 * idx[1]], &pos_[3 * idx[2]]};
    float e1[3], e2[3], n[3];
    sub(v[1], v[0], e1);
    sub(v[2], v[0], e2);
    cross(e1, e2, n);
    float len = std::sqrt(dot(n, n));
    if (len < 1e-20f) continue;
    for (int k = 0; k < 3; ++k) n[k] /= len;
    std::copy(n, n + 3, &face_n_[3 * f]);
    for (int k = 0; k < 3; ++k) {
      float u[3], w[3];
      sub(v[(k + 1) % 3], v[k], u);
      sub(v[(k + 2) % 3], v[k], w);
      float lu = std::sqrt(dot(u, u)), lw = std::sqrt(dot(w, w));
      float ang = 0;
      if (lu > 0 && lw > 0) ang = std::acos(std::clamp(dot(u, w) / (lu * lw), -1.f, 1.f));
      for (int j = 0; j < 3; ++j) vert_n_[3 * idx[k] + j] += ang * n[j];
      int e = face_edges_[3 * f + k];
      for (int j = 0; j < 3; ++j) edge_n_[3 * e + j] += n[j];
    }
  }

  // Grid over the bounding box expanded by the radius.
  float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                 std::numeric_limits<float>::max()};
  float hi[3] = {-lo[0], -lo[1], -lo[2]};
  for (int f : active_)
    for (int m = 0; m < 3; ++m)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], pos_[3 * faces_[3 * f + m] + k]);
        hi[k] = std::max(hi[k], pos_[3 * faces_[3 * f + m] + k]);
      }
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::max(lo[k], roi_lo[k] - radius_);
    hi[k] = std::min(hi[k], roi_hi[k] + radius_);
  }
  if (active_.empty() || lo[0] > hi[0] || lo[1] > hi[1] || lo[2] > hi[2]) {
    dims_[0] = dims_[1] = dims_[2] = 0;
    cell_start_.assign(1, 0);
    cell_tris_.clear();
    return;
  }
  for (int k = 0; k < 3; ++k) {
    origin_[k] = lo[k] - radius_ - 1e-4f;
    dims_[k] = std::max(1, static_cast<int>(std::ceil((hi[k] - lo[k] + 2 * radius_ + 2e-4f) / cell_)));
  }
  const size_t ncells = static_cast<size_t>(dims_[0]) * dims_[1] * dims_[2];
  cell_start_.assign(ncells + 1, 0);
  auto cell_range = [&](int f, int* c0, int* c1) {
    const int* idx = &faces_[3 * f];
    for (int k = 0; k < 3; ++k) {
      float mn = std::min({pos_[3 * idx[0] + k], pos_[3 * idx[1] + k], pos_[3 * idx[2] + k]}) - radius_;
      float mx = std::max({pos_[3 * idx[0] + k], pos_[3 * idx[1] + k], pos_[3 * idx[2] + k]}) + radius_;
      c0[k] = std::clamp(static_cast<int>((mn - origin_[k]) / cell_), 0, dims_[k] - 1);
      c1[k] = std::clamp(static_cast<int>((mx - origin_[k]) / cell_), 0, dims_[k] - 1);
    }
  };
  int c0[3], c1[3];
  for (int f : active_) {
    cell_range(f, c0, c1);
    for (int x = c0[0]; x <= c1[0]; ++x)
      for (int y = c0[1]; y <= c1[1]; ++y)
        for (int z = c0[2]; z <= c1[2]; ++z) ++cell_start_[(static_cast<size_t>(x) * dims_[1] + y) * dims_[2] + z + 1];
  }
  for (size_t c = 0; c < ncells; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_tris_.resize(cell_start_[ncells]);
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  auto& fill = fill_;
  for (int f : active_) {
    cell_range(f, c0, c1);
    for (int x = c0[0]; x <= c1[0]; ++x)
      for (int y = c0[1]; y <= c1[1]; ++y)
        for (int z = c0[2]; z <= c1[2]; ++z) cell_tris_[fill[(static_cast<size_t>(x) * dims_[1] + y) * dims_[2] + z]++] = f;
  }
}

bool MeshCollider::closest(const float p[3], SurfaceHit& hit) const {
  int c[3];
  for (int k = 0; k < 3; ++k) {
    float g = (p[k] - origin_[k]) / cell_;
    if (!(g >= 0) || g >= dims_[k]) return false;
    c[k] = static_cast<int>(g);
  }
  const size_t cell = (static_cast<size_t>(c[0]) * dims_[1] + c[1]) * dims_[2] + c[2];
  float best = radius_ * radius_;
  int best_tri = -1, best_feature = 0;
  float best_bary[3] = {0, 0, 0};
  for (int32_t i = cell_start_[cell]; i < cell_start_[cell + 1]; ++i) {
    const int f = cell_tris_[i];
    const int* idx = &faces_[3 * f];
    float bary[3];
    int feature;
    float d2 = closest_point_triangle(p, &pos_[3 * idx[0]], &pos_[3 * idx[1]], &pos_[3 * idx[2]], bary, feature);
    if (d2 < best) {
      best = d2;
      best_tri = f;
      best_feature = feature;
      std::copy(bary, bary + 3, best_bary);
    }
  }
  if (best_tri < 0) return false;
  const int* idx = &faces_[3 * best_tri];
  hit.tri = best_tri;
  std::copy(best_bary, best_bary + 3, hit.bary);
  for (int k = 0; k < 3; ++k)
    hit.point[k] = best_bary[0] * pos_[3 * idx[0] + k] + best_bary[1] * pos_[3 * idx[1] + k] +
                   best_bary[2] * pos_[3 * idx[2] + k];
  const float* pn;
  if (best_feature == 0)
    pn = &face_n_[3 * best_tri];
  else if (best_feature <= 3)
    pn = &vert_n_[3 * idx[best_feature - 1]];
  else
    pn = &edge_n_[3 * face_edges_[3 * best_tri + (best_feature - 4)]];
  float d[3];
  sub(p, hit.point, d);
  const float dist = std::sqrt(best);
  const bool inside = dot(d, pn) < 0;
  hit.signed_dist = inside ? -dist : dist;
  if (dist > 1e-7f) {
    for (int k = 0; k < 3; ++k) hit.normal[k] = (inside ? -d[k] : d[k]) / dist;
  } else {
    float l = std::sqrt(dot(pn, pn));
    for (int k = 0; k < 3; ++k) hit.normal[k] = l > 0 ? pn[k] / l : 0.f;
  }
  return true;
}

}  // namespace pd
