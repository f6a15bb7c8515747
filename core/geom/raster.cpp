#include "core/geom/raster.h"

#include "core/util/error.h"

namespace pd {

size_t DepthBuffer::covered() const {
  size_t n = 0;
  for (float d : depth) n += std::isfinite(d);
  return n;
}

ScreenPoints project_points(const Camera& camera, const std::vector<float>& points) {
  const size_t n = points.size() / 3;
  ScreenPoints s;
  s.u.resize(n);
  s.v.resize(n);
  s.z.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const auto p = camera.project({points[3 * i], points[3 * i + 1], points[3 * i + 2]});
    s.u[i] = p[0];
    s.v[i] = p[1];
    s.z[i] = p[2];
  }
  return s;
}

void raster_face_out_of_range(const std::string& where) { throw_error(where, "face index out of range"); }

}  // namespace pd
