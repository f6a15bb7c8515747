#include "core/fit/soft_render.h"

#include <algorithm>
#include <cmath>
#include <limits>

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
    std::vector<double> u(nv), v(nv), z(nv);
    std::vector<std::array<double, 3>> Xc(nv);
    for (size_t i = 0; i < nv; ++i) {
      Xc[i] = cam.to_camera({V[3 * i], V[3 * i + 1], V[3 * i + 2]});
      z[i] = Xc[i][2];
      u[i] = cam.fx * Xc[i][0] / z[i] + cam.cx;
      v[i] = cam.fy * Xc[i][1] / z[i] + cam.cy;
    }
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
    for (size_t f = 0; f + 2 < F.size(); f += 3) {
      unsigned a = F[f], b = F[f + 1], c = F[f + 2];
      if (a >= nv || b >= nv || c >= nv) throw_error("soft_render", "face index out of range");
      if (z[a] <= 1e-3 || z[b] <= 1e-3 || z[c] <= 1e-3) continue;
      double area = (u[b] - u[a]) * (v[c] - v[a]) - (u[c] - u[a]) * (v[b] - v[a]);
      if (std::abs(area) < 1e-12) continue;
      int x0 = std::max(0, int(std::ceil(std::min({u[a], u[b], u[c]}))));
      int x1 = std::min(W - 1, int(std::floor(std::max({u[a], u[b], u[c]}))));
      int y0 = std::max(0, int(std::ceil(std::min({v[a], v[b], v[c]}))));
      int y1 = std::min(H - 1, int(std::floor(std::max({v[a], v[b], v[c]}))));
      double ia = 1 / z[a], ib = 1 / z[b], ic = 1 / z[c];
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          double w0 = ((u[b] - x) * (v[c] - y) - (u[c] - x) * (v[b] - y)) / area;
          double w1 = ((u[c] - x) * (v[a] - y) - (u[a] - x) * (v[c] - y)) / area;
          double w2 = 1 - w0 - w1;
          if (w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9) continue;
          double iz = w0 * ia + w1 * ib + w2 * ic;
          float d = float(1 / iz);
          size_t pix = size_t(y) * W + x;
          if (d >= fr.depth[pix]) continue;
          // Perspective-correct attribute weights.
          double p0 = w0 * ia / iz, p1 = w1 * ib / iz, p2 = w2 * ic / iz;
          double n[3];
          for (int q = 0; q < 3; ++q) n[q] = p0 * N[a][q] + p1 * N[b][q] + p2 * N[c][q];
          double nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
          if (nl > 0)
            for (auto& q : n) q /= nl;
          // Face the camera: the view ray at this pixel.
          double ray[3] = {(x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0};
          double dotv = n[0] * ray[0] + n[1] * ray[1] + n[2] * ray[2];
          if (dotv > 0) {
            if (!m.two_sided) continue;
            for (auto& q : n) q = -q;
          }
          double lam = std::max(0.0, -(n[0] * L[0] + n[1] * L[1] + n[2] * L[2]));
          double shade = light.ambient + light.diffuse * lam;
          std::array<float, 3> col = m.color;
          if (!m.colors.empty())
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
        }
    }
  }

  for (size_t pi = 0; pi < points.size(); ++pi) {
    const SoftPoints& P = points[pi];
    if (!P.points) continue;
    const auto& X = *P.points;
    const size_t n = X.size() / 3;
    int r = int(std::ceil(P.radius_px));
    for (size_t i = 0; i < n; ++i) {
      if (!P.visible.empty() && !P.visible[i]) continue;
      auto p = cam.project({X[3 * i], X[3 * i + 1], X[3 * i + 2]});
      if (!(p[2] > 1e-3)) continue;
      std::array<float, 3> col = P.color;
      if (!P.colors.empty())
        for (int q = 0; q < 3; ++q) col[q] = P.colors[3 * i + q];
      int cx = int(std::lround(p[0])), cy = int(std::lround(p[1]));
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          int x = cx + dx, y = cy + dy;
          if (x < 0 || y < 0 || x >= W || y >= H) continue;
          double ex = x - p[0], ey = y - p[1];
          if (ex * ex + ey * ey > P.radius_px * P.radius_px) continue;
          size_t pix = size_t(y) * W + x;
          if (P.depth_test && p[2] > fr.depth[pix] + 2.5e-3) continue;
          if (p[2] < fr.depth[pix]) fr.depth[pix] = float(p[2]);
          fr.id[pix] = int16_t(1000 + pi);
          for (int q = 0; q < 3; ++q) fr.rgb.data[3 * pix + q] = uint8_t(std::clamp(col[q], 0.f, 1.f) * 255.f + 0.5f);
        }
    }
  }
  return fr;
}

}  // namespace pd
