#include "core/fit/soft_render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/geom/raster.h"
#include "core/util/error.h"

namespace pd {

SoftFrame soft_render(const Camera& cam, const std::vector<SoftMesh>& meshes, const std::vector<SoftPoints>& points,
                      const ImageU8* background, std::array<uint8_t, 3> clear, const SoftLight& light) {
  const int W = cam.width, H = cam.height;
  if (W <= 0 || H <= 0) throw_error("soft_render", "camera image size must be positive");
  SoftFrame fr;
  fr.rgb.width = W;
  fr.rgb.height = H;
  fr.rgb.channels = 3;
  fr.rgb.data.resize(size_t(W) * H * 3);
  if (background) {
    if (background->width != W || background->height != H)
      throw_error("soft_render", "background size differs from the camera image size");
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        for (int c = 0; c < 3; ++c) fr.rgb.at(x, y, c) = background->at(x, y, background->channels >= 3 ? c : 0);
  } else {
    for (size_t i = 0; i < size_t(W) * H; ++i)
      for (int c = 0; c < 3; ++c) fr.rgb.data[3 * i + c] = clear[c];
  }
  fr.depth.assign(size_t(W) * H, std::numeric_limits<float>::infinity());
  fr.id.assign(size_t(W) * H, -1);
  std::array<float, 3> L = light.direction;
  float ln = std::sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2]);
  for (auto& l : L) l /= ln;

  for (size_t mi = 0; mi < meshes.size(); ++mi) {
    const SoftMesh& m = meshes[mi];
    if (!m.vertices || !m.faces) continue;
    const auto& V = *m.vertices;
    const auto& F = *m.faces;
    const size_t nv = V.size() / 3;
    if (!m.colors.empty() && m.colors.size() != V.size()) throw_error("soft_render", "mesh colours must be V*3");
    for (unsigned id : F)
      if (id >= nv) throw_error("soft_render", "face index out of range");
    const int A = m.attribute_dim;
    if (m.texture && (!m.attributes || A < 1 || m.attributes->size() != nv * size_t(A)))
      throw_error("soft_render", "a textured mesh needs V*attribute_dim attributes");
    if (!m.light_visibility.empty() && m.light_visibility.size() != nv)
      throw_error("soft_render", "mesh light visibility must be V values");
    std::vector<float> attr(std::max(A, 0));
    const ScreenPoints screen = project_points(cam, V);
    std::vector<std::array<double, 3>> Xc(nv);
    for (size_t i = 0; i < nv; ++i) Xc[i] = cam.to_camera({V[3 * i], V[3 * i + 1], V[3 * i + 2]});
    // Smooth vertex normals (camera frame, area weighted).
    std::vector<std::array<double, 3>> N(nv, {0, 0, 0});
    for (size_t f = 0; f + 2 < F.size(); f += 3) {
      auto &a = Xc[F[f]], &b = Xc[F[f + 1]], &c = Xc[F[f + 2]];
      double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
      for (int k = 0; k < 3; ++k)
        for (int q = 0; q < 3; ++q) N[F[f + k]][q] += n[q];
    }
    for (auto& n : N) {
      double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (l > 0)
        for (auto& q : n) q /= l;
    }
    raster_mesh(screen, F, W, H, 1e-3, "soft_render", [&](const MeshFragment& fr_) {
      const size_t pix = fr_.pixel;
      const float d = fr_.depth;
      if (d >= fr.depth[pix]) return;
      const unsigned a = fr_.ids[0], b = fr_.ids[1], c = fr_.ids[2];
      // Perspective-correct attribute weights.
      const std::array<double, 3> p = fr_.triangle->attribute_weights(fr_.w);
      const double p0 = p[0], p1 = p[1], p2 = p[2];
      double n[3];
      for (int q = 0; q < 3; ++q) n[q] = p0 * N[a][q] + p1 * N[b][q] + p2 * N[c][q];
      double nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (nl > 0)
        for (auto& q : n) q /= nl;
      // Face the camera: the view ray at this pixel.
      double ray[3] = {(fr_.x - cam.cx) / cam.fx, (fr_.y - cam.cy) / cam.fy, 1.0};
      double dotv = n[0] * ray[0] + n[1] * ray[1] + n[2] * ray[2];
      if (dotv > 0) {
        if (!m.two_sided) return;
        for (auto& q : n) q = -q;
      }
      double lam = std::max(0.0, -(n[0] * L[0] + n[1] * L[1] + n[2] * L[2]));
      if (!m.light_visibility.empty())
        lam *= p0 * m.light_visibility[a] + p1 * m.light_visibility[b] + p2 * m.light_visibility[c];
      double shade = light.ambient + light.diffuse * lam;
      std::array<float, 3> col = m.color;
      if (m.texture) {
        const float* At = m.attributes->data();
        for (int q = 0; q < A; ++q)
          attr[q] = float(p0 * At[size_t(a) * A + q] + p1 * At[size_t(b) * A + q] + p2 * At[size_t(c) * A + q]);
        col = m.texture(attr.data());
      } else if (!m.colors.empty())
        for (int q = 0; q < 3; ++q)
          col[q] = float(p0 * m.colors[3 * a + q] + p1 * m.colors[3 * b + q] + p2 * m.colors[3 * c + q]);
      for (int q = 0; q < 3; ++q) {
        double val = std::clamp(col[q] * shade, 0.0, 1.0) * 255.0;
        uint8_t& dst = fr.rgb.data[3 * pix + q];
        dst = uint8_t(std::lround(m.opacity * val + (1 - m.opacity) * dst));
      }
      if (m.opacity >= 1.0f) {
        fr.depth[pix] = d;
        fr.id[pix] = int16_t(mi);
      }
    });
  }

  for (size_t pi = 0; pi < points.size(); ++pi) {
    const SoftPoints& P = points[pi];
    if (!P.points) continue;
    const auto& X = *P.points;
    const size_t n = X.size() / 3;
    for (size_t i = 0; i < n; ++i) {
      if (!P.visible.empty() && !P.visible[i]) continue;
      auto p = cam.project({X[3 * i], X[3 * i + 1], X[3 * i + 2]});
      if (!(p[2] > 1e-3)) continue;
      std::array<float, 3> col = P.color;
      if (!P.colors.empty())
        for (int q = 0; q < 3; ++q) col[q] = P.colors[3 * i + q];
      raster_point(p[0], p[1], P.radius_px, W, H, [&](int, int, size_t pix) {
        if (P.depth_test && p[2] > fr.depth[pix] + 2.5e-3) return;
        if (p[2] < fr.depth[pix]) fr.depth[pix] = float(p[2]);
        fr.id[pix] = int16_t(1000 + pi);
        for (int q = 0; q < 3; ++q) fr.rgb.data[3 * pix + q] = uint8_t(std::clamp(col[q], 0.f, 1.f) * 255.f + 0.5f);
      });
    }
  }
  return fr;
}

}  // namespace pd
