// The CPU rasteriser of the core (torch-free): depth-tested triangles with
// barycentric weights, and points drawn as discs of a pixel radius. Every CPU
// image of the core goes through it: body-depth visibility (core/fit/visibility.h),
// the soft renderer of previews and the synthetic sample photo (core/fit/soft_render.h),
// the garment previews (core/garment/preview.h) and the point-splat masks of the fit.
//
// Screen space: pixel coordinates (u right, v down, the centre of pixel (column x,
// row y) at (x, y)); an image of width x height pixels. A pixel belongs to a triangle
// when its centre is inside or on it (every barycentric weight >= -1e-9).
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "core/geom/camera.h"

namespace pd {

// Depth buffer: one float per pixel (row-major, rows top to bottom), +inf where
// nothing was drawn; smaller is nearer.
struct DepthBuffer {
  int width = 0, height = 0;
  std::vector<float> depth;  // height*width

  DepthBuffer() = default;
  DepthBuffer(int w, int h) : width(w), height(h), depth(size_t(w) * h, std::numeric_limits<float>::infinity()) {}
  float at(int x, int y) const { return depth[size_t(y) * width + x]; }
  // Depth test of pixel index `pixel`: true (and the depth stored) when `d` is nearer.
  bool test_and_set(size_t pixel, float d) {
    if (!(d < depth[pixel])) return false;
    depth[pixel] = d;
    return true;
  }
  size_t covered() const;  // pixels with a finite depth
};

// A pixel covered by a triangle: screen-space barycentric weights w (sum 1) of its
// vertices 0, 1, 2 at the pixel centre.
struct TriangleFragment {
  int x, y;
  size_t pixel;  // y * width + x
  double w[3];
};

// Calls fragment(const TriangleFragment&) for each pixel of a width x height image
// whose centre lies in the screen triangle (u[k], v[k]), rows top to bottom, each row
// left to right. Degenerate triangles (|twice the signed area| < 1e-12 px^2) and
// pixels outside the image are skipped.
template <class Fragment>
void raster_triangle(const double u[3], const double v[3], int width, int height, Fragment&& fragment) {
  const double area = (u[1] - u[0]) * (v[2] - v[0]) - (u[2] - u[0]) * (v[1] - v[0]);
  if (std::abs(area) < 1e-12) return;
  const int x0 = std::max(0, int(std::ceil(std::min({u[0], u[1], u[2]}))));
  const int x1 = std::min(width - 1, int(std::floor(std::max({u[0], u[1], u[2]}))));
  const int y0 = std::max(0, int(std::ceil(std::min({v[0], v[1], v[2]}))));
  const int y1 = std::min(height - 1, int(std::floor(std::max({v[0], v[1], v[2]}))));
  if (x0 > x1 || y0 > y1) return;
  TriangleFragment f;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      f.w[0] = ((u[1] - x) * (v[2] - y) - (u[2] - x) * (v[1] - y)) / area;
      f.w[1] = ((u[2] - x) * (v[0] - y) - (u[0] - x) * (v[2] - y)) / area;
      f.w[2] = 1.0 - f.w[0] - f.w[1];
      const double eps = -1e-9;
      if (f.w[0] < eps || f.w[1] < eps || f.w[2] < eps) continue;
      f.x = x;
      f.y = y;
      f.pixel = size_t(y) * width + x;
      fragment(static_cast<const TriangleFragment&>(f));
    }
}

// Perspective-correct interpolation over a triangle with camera depths z[k] > 0:
// 1/z is linear in screen space.
struct PerspectiveTriangle {
  double inv_z[3];
  explicit PerspectiveTriangle(const double z[3]) : inv_z{1.0 / z[0], 1.0 / z[1], 1.0 / z[2]} {}
  // 1/z at screen weights w.
  double inverse_depth(const double w[3]) const { return w[0] * inv_z[0] + w[1] * inv_z[1] + w[2] * inv_z[2]; }
  // Camera depth at screen weights w.
  double depth(const double w[3]) const { return 1.0 / inverse_depth(w); }
  // Attribute weights (sum 1) at screen weights w: p[k] = w[k] / z[k] / (1/z).
  std::array<double, 3> attribute_weights(const double w[3]) const {
    const double iz = inverse_depth(w);
    return {w[0] * inv_z[0] / iz, w[1] * inv_z[1] / iz, w[2] * inv_z[2] / iz};
  }
};

// Screen positions of world points (N*3) through a camera: u, v (pixels) and z (camera depth).
struct ScreenPoints {
  std::vector<double> u, v, z;
  size_t size() const { return z.size(); }
};
ScreenPoints project_points(const Camera& camera, const std::vector<float>& points);

// A triangle of a mesh, as seen by raster_mesh's callback.
struct MeshFragment : TriangleFragment {
  size_t face;        // index of the triangle (faces[3*face .. 3*face+2])
  unsigned ids[3];    // its vertex ids
  float depth;        // perspective-correct camera z
  const PerspectiveTriangle* triangle;  // for attribute weights
};

// Perspective rasterisation of a mesh (faces F*3 vertex ids into `screen`): calls
// fragment(const MeshFragment&) for every covered pixel of every triangle in face order.
// Triangles with a vertex at z <= near are skipped; a face id out of range throws
// pd::Error naming `where`. Depth testing is the callback's (see DepthBuffer::test_and_set).
template <class Fragment>
void raster_mesh(const ScreenPoints& screen, const std::vector<unsigned>& faces, int width, int height, double near,
                 const std::string& where, Fragment&& fragment);

// Calls pixel(int x, int y, size_t pixel) for each pixel of a width x height image whose
// centre is within `radius_px` of the screen point (u, v) (a disc; the pixels
// round(u) +- ceil(radius), round(v) +- ceil(radius) are tried, rows top to bottom).
// The squared radius is computed in the radius' own type (float or double).
template <class Radius, class Pixel>
void raster_point(double u, double v, Radius radius_px, int width, int height, Pixel&& pixel) {
  const int r = int(std::ceil(radius_px));
  const Radius radius_sq = radius_px * radius_px;
  const int cx = int(std::lround(u)), cy = int(std::lround(v));
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) {
      const int x = cx + dx, y = cy + dy;
      if (x < 0 || y < 0 || x >= width || y >= height) continue;
      const double ex = x - u, ey = y - v;
      if (ex * ex + ey * ey > radius_sq) continue;
      pixel(x, y, size_t(y) * width + x);
    }
}

// ------------------------------------------------------------------ implementation

[[noreturn]] void raster_face_out_of_range(const std::string& where);

template <class Fragment>
void raster_mesh(const ScreenPoints& s, const std::vector<unsigned>& faces, int width, int height, double near,
                 const std::string& where, Fragment&& fragment) {
  const size_t V = s.size();
  MeshFragment m;
  for (size_t f = 0; f + 2 < faces.size(); f += 3) {
    const unsigned a = faces[f], b = faces[f + 1], c = faces[f + 2];
    if (a >= V || b >= V || c >= V) raster_face_out_of_range(where);
    if (s.z[a] <= near || s.z[b] <= near || s.z[c] <= near) continue;
    const double u[3] = {s.u[a], s.u[b], s.u[c]}, v[3] = {s.v[a], s.v[b], s.v[c]}, z[3] = {s.z[a], s.z[b], s.z[c]};
    const PerspectiveTriangle tri(z);
    m.face = f / 3;
    m.ids[0] = a;
    m.ids[1] = b;
    m.ids[2] = c;
    m.triangle = &tri;
    raster_triangle(u, v, width, height, [&](const TriangleFragment& t) {
      static_cast<TriangleFragment&>(m) = t;
      m.depth = float(1.0 / tri.inverse_depth(t.w));
      fragment(static_cast<const MeshFragment&>(m));
    });
  }
}

}  // namespace pd
