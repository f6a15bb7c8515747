#include "core/garment/garment_mesh.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "core/util/error.h"

namespace pd {

std::vector<int32_t> mesh_edges(const std::vector<int32_t>& faces) {
  std::vector<int64_t> keys;
  keys.reserve(faces.size());
  for (size_t f = 0; f + 2 < faces.size(); f += 3) {
    for (int k = 0; k < 3; ++k) {
      int64_t a = faces[f + k], b = faces[f + (k + 1) % 3];
      if (a > b) std::swap(a, b);
      keys.push_back((a << 32) | b);
    }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<int32_t> edges;
  edges.reserve(keys.size() * 2);
  for (int64_t k : keys) {
    edges.push_back(static_cast<int32_t>(k >> 32));
    edges.push_back(static_cast<int32_t>(k & 0xffffffff));
  }
  return edges;
}

static double tri_area(const float* p, const int32_t* f) {
  const float* a = p + 3 * f[0];
  const float* b = p + 3 * f[1];
  const float* c = p + 3 * f[2];
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  return 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

double mesh_area(const std::vector<float>& positions, const std::vector<int32_t>& faces) {
  double s = 0;
  for (size_t f = 0; f + 2 < faces.size(); f += 3) s += tri_area(positions.data(), faces.data() + f);
  return s;
}

SurfaceSites sample_surface_sites(const std::vector<float>& positions, const std::vector<int32_t>& faces, int n,
                                  uint64_t seed) {
  SurfaceSites out;
  const size_t nf = faces.size() / 3;
  std::vector<double> cdf(nf);
  double total = 0;
  for (size_t f = 0; f < nf; ++f) {
    total += tri_area(positions.data(), faces.data() + 3 * f);
    cdf[f] = total;
  }
  if (!(total > 0)) {
    out.degenerate_points = n;
    return out;
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  out.face.resize(n);
  out.s.resize(n);
  out.t.resize(n);
  for (int i = 0; i < n; ++i) {
    double r = U(rng) * total;
    size_t f = std::lower_bound(cdf.begin(), cdf.end(), r) - cdf.begin();
    if (f >= nf) f = nf - 1;
    double s = U(rng), t = U(rng);
    if (s + t > 1) {
      s = 1 - s;
      t = 1 - t;
    }
    out.face[i] = static_cast<int32_t>(f);
    out.s[i] = s;
    out.t[i] = t;
  }
  return out;
}

std::vector<float> surface_points(const std::vector<float>& positions, const std::vector<int32_t>& faces,
                                  const SurfaceSites& sites) {
  if (sites.degenerate_points > 0) {
    std::vector<float> out(static_cast<size_t>(sites.degenerate_points) * 3, 0.f);
    double c[3] = {0, 0, 0};
    size_t nv = positions.size() / 3;
    for (size_t i = 0; i < nv; ++i)
      for (int k = 0; k < 3; ++k) c[k] += positions[3 * i + k] / std::max<size_t>(nv, 1);
    for (int i = 0; i < sites.degenerate_points; ++i)
      for (int k = 0; k < 3; ++k) out[3 * i + k] = static_cast<float>(c[k]);
    return out;
  }
  const size_t n = sites.face.size();
  std::vector<float> out(n * 3, 0.f);
  for (size_t i = 0; i < n; ++i) {
    const size_t f = static_cast<size_t>(sites.face[i]);
    if (3 * f + 2 >= faces.size()) throw_error("surface_points", "sample site on face " + std::to_string(f) +
                                                                     " of a mesh with " + std::to_string(faces.size() / 3) + " faces");
    const double s = sites.s[i], t = sites.t[i];
    const float* a = positions.data() + 3 * faces[3 * f];
    const float* b = positions.data() + 3 * faces[3 * f + 1];
    const float* c = positions.data() + 3 * faces[3 * f + 2];
    for (int k = 0; k < 3; ++k) out[3 * i + k] = static_cast<float>(a[k] + s * (b[k] - a[k]) + t * (c[k] - a[k]));
  }
  return out;
}

std::vector<float> sample_surface(const std::vector<float>& positions, const std::vector<int32_t>& faces, int n,
                                  uint64_t seed) {
  return surface_points(positions, faces, sample_surface_sites(positions, faces, n, seed));
}

}  // namespace pd
