#include "core/garment/preview.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/body/body.h"
#include "core/garment/dataset_io.h"
#include "core/geom/raster.h"
#include "core/io/image.h"
#include "core/util/error.h"
#include "core/util/files.h"

namespace pd {

std::vector<uint8_t> render_preview(const std::vector<PreviewMesh>& meshes, int size) {
  const int W = 2 * size, H = size;
  std::vector<uint8_t> img(static_cast<size_t>(W) * H * 3, 255);
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
  for (const auto& m : meshes)
    for (size_t i = 0; i + 2 < m.vertices.size(); i += 3)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], m.vertices[i + k]);
        hi[k] = std::max(hi[k], m.vertices[i + k]);
      }
  const float extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]}) * 1.05f;
  const float scale = size / std::max(extent, 1e-6f);
  const float cy = 0.5f * (lo[1] + hi[1]);
  for (int view = 0; view < 2; ++view) {
    // Orthographic: the nearer surface has the larger coordinate along the view axis,
    // stored negated so that the depth buffer's smaller-is-nearer test applies.
    DepthBuffer zbuf(size, size);
    const float cx = view == 0 ? 0.5f * (lo[0] + hi[0]) : 0.5f * (lo[2] + hi[2]);
    for (const auto& m : meshes) {
      auto proj = [&](int v, float& px, float& py, float& pz) {
        const float* p = &m.vertices[3 * v];
        float h = view == 0 ? p[0] : -p[2];
        pz = view == 0 ? p[2] : p[0];
        px = (h - (view == 0 ? cx : -cx)) * scale + size * 0.5f;
        py = -(p[1] - cy) * scale + size * 0.5f;
      };
      for (size_t f = 0; f + 2 < m.faces.size(); f += 3) {
        float x[3], y[3], z[3];
        for (int k = 0; k < 3; ++k) proj(m.faces[f + k], x[k], y[k], z[k]);
        const float* a = &m.vertices[3 * m.faces[f]];
        const float* b = &m.vertices[3 * m.faces[f + 1]];
        const float* c = &m.vertices[3 * m.faces[f + 2]];
        float u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        float n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
        float nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (nl < 1e-12f) continue;
        float facing = std::abs(view == 0 ? n[2] : n[0]) / nl;
        float shade = 0.35f + 0.65f * facing;
        uint8_t rgb[3];
        for (int k = 0; k < 3; ++k) rgb[k] = static_cast<uint8_t>(std::clamp(255.f * m.rgb[k] * shade, 0.f, 255.f));
        const double su[3] = {x[0], x[1], x[2]}, sv[3] = {y[0], y[1], y[2]};
        raster_triangle(su, sv, size, size, [&](const TriangleFragment& t) {
          const float zz = static_cast<float>(t.w[0] * z[0] + t.w[1] * z[1] + t.w[2] * z[2]);
          if (!zbuf.test_and_set(t.pixel, -zz)) return;
          uint8_t* px = &img[(static_cast<size_t>(t.y) * W + view * size + t.x) * 3];
          for (int k = 0; k < 3; ++k) px[k] = rgb[k];
        });
      }
    }
  }
  return img;
}

void write_ppm(const std::string& path, const std::vector<uint8_t>& rgb, int width, int height) {
  std::string s = "P6\n" + std::to_string(width) + " " + std::to_string(height) + "\n255\n";
  s.append(reinterpret_cast<const char*>(rgb.data()), rgb.size());
  write_file_atomic(path, s);
}

void write_preview(const std::string& path, const std::vector<uint8_t>& rgb, int width, int height) {
  if (path.size() > 4 && path.substr(path.size() - 4) == ".png") {
#ifdef POINTDRAPE_HAVE_IMAGE
    save_image(path, ImageU8{width, height, 3, rgb});  // core/io (OpenCV), atomic
#else
    throw_error(path, "PNG previews need OpenCV (image I/O, this build has none): write a .ppm preview");
#endif
  } else {
    write_ppm(path, rgb, width, height);
  }
}

void preview_dataset_sample(const std::string& dataset_dir, int outfit_index, int pose_index,
                            const std::string& body_path, const std::string& out_image, int size) {
  GarmentFrame fr = load_garment_frame(dataset_dir, outfit_index, pose_index);
  Body body(body_path.empty() ? default_body_path() : body_path);
  BodyParams bp;
  bp.pose = fr.pose;
  bp.betas = fr.betas;
  bp.trans = fr.trans;
  PosedBody pb = body.pose(bp);
  PreviewMesh bm, gm;
  bm.vertices = pb.vertices;
  bm.faces.assign(body.faces().begin(), body.faces().end());
  gm.vertices = fr.vertices;
  gm.faces = fr.faces;
  gm.rgb[0] = 0.25f;
  gm.rgb[1] = 0.45f;
  gm.rgb[2] = 0.9f;
  write_preview(out_image, render_preview({bm, gm}, size), 2 * size, size);
}

}  // namespace pd
