#include "core/fit/visibility.h"

#include <algorithm>
#include <cmath>

#include "core/util/error.h"

namespace pd {

size_t DepthMap::covered() const {
  size_t n = 0;
  for (float d : depth) n += std::isfinite(d);
  return n;
}

DepthMap rasterize_depth(const std::vector<float>& vertices, const std::vector<unsigned>& faces, const Camera& cam,
                         double near) {
  if (cam.width <= 0 || cam.height <= 0) throw_error("rasterize_depth", "camera image size must be positive");
  if (vertices.size() % 3 || faces.size() % 3) throw_error("rasterize_depth", "vertices and faces must be triples");
  const size_t V = vertices.size() / 3;
  DepthMap dm;
  dm.width = cam.width;
  dm.height = cam.height;
  dm.depth.assign(size_t(cam.width) * cam.height, std::numeric_limits<float>::infinity());
  std::vector<double> u(V), v(V), z(V);
  for (size_t i = 0; i < V; ++i) {
    auto p = cam.project({vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]});
    u[i] = p[0];
    v[i] = p[1];
    z[i] = p[2];
  }
  for (size_t f = 0; f + 2 < faces.size(); f += 3) {
    unsigned a = faces[f], b = faces[f + 1], c = faces[f + 2];
    if (a >= V || b >= V || c >= V) throw_error("rasterize_depth", "face index out of range");
    if (z[a] <= near || z[b] <= near || z[c] <= near) continue;
    double area = (u[b] - u[a]) * (v[c] - v[a]) - (u[c] - u[a]) * (v[b] - v[a]);
    if (std::abs(area) < 1e-12) continue;
    int x0 = std::max(0, int(std::ceil(std::min({u[a], u[b], u[c]}))));
    int x1 = std::min(cam.width - 1, int(std::floor(std::max({u[a], u[b], u[c]}))));
    int y0 = std::max(0, int(std::ceil(std::min({v[a], v[b], v[c]}))));
    int y1 = std::min(cam.height - 1, int(std::floor(std::max({v[a], v[b], v[c]}))));
    if (x0 > x1 || y0 > y1) continue;
    // Perspective-correct depth: interpolate 1/z linearly in screen space.
    double ia = 1.0 / z[a], ib = 1.0 / z[b], ic = 1.0 / z[c];
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        double w0 = ((u[b] - x) * (v[c] - y) - (u[c] - x) * (v[b] - y)) / area;
        double w1 = ((u[c] - x) * (v[a] - y) - (u[a] - x) * (v[c] - y)) / area;
        double w2 = 1.0 - w0 - w1;
        const double eps = -1e-9;
        if (w0 < eps || w1 < eps || w2 < eps) continue;
        float d = float(1.0 / (w0 * ia + w1 * ib + w2 * ic));
        float& dst = dm.depth[size_t(y) * cam.width + x];
        if (d < dst) dst = d;
      }
  }
  return dm;
}

std::vector<uint8_t> visible_points(const std::vector<float>& points, const DepthMap& dm, const Camera& cam,
                                    double tol) {
  if (dm.width != cam.width || dm.height != cam.height)
    throw_error("visible_points", "depth map size differs from the camera image size");
  const size_t N = points.size() / 3;
  std::vector<uint8_t> vis(N, 1);
  for (size_t i = 0; i < N; ++i) {
    auto p = cam.project({points[3 * i], points[3 * i + 1], points[3 * i + 2]});
    if (p[2] <= 0) {
      vis[i] = 0;
      continue;
    }
    int x = int(std::lround(p[0])), y = int(std::lround(p[1]));
    if (x < 0 || y < 0 || x >= dm.width || y >= dm.height) continue;
    float d = dm.at(x, y);
    if (std::isfinite(d) && p[2] > d + tol) vis[i] = 0;
  }
  return vis;
}

}  // namespace pd
