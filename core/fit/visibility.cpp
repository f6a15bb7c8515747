#include "core/fit/visibility.h"

#include <algorithm>
#include <cmath>

#include "core/util/error.h"

namespace pd {

DepthMap rasterize_depth(const std::vector<float>& vertices, const std::vector<unsigned>& faces, const Camera& cam,
                         double near) {
  if (cam.width <= 0 || cam.height <= 0) throw_error("rasterize_depth", "camera image size must be positive");
  if (vertices.size() % 3 || faces.size() % 3) throw_error("rasterize_depth", "vertices and faces must be triples");
  DepthMap dm(cam.width, cam.height);
  raster_mesh(project_points(cam, vertices), faces, cam.width, cam.height, near, "rasterize_depth",
              [&](const MeshFragment& f) { dm.test_and_set(f.pixel, f.depth); });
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
