#include "core/garment/preview.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <zlib.h>

#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/garment/dataset_io.h"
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
    std::vector<float> zbuf(static_cast<size_t>(size) * size, -std::numeric_limits<float>::max());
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
        float den = (y[1] - y[2]) * (x[0] - x[2]) + (x[2] - x[1]) * (y[0] - y[2]);
        if (std::abs(den) < 1e-9f) continue;
        int i0 = std::max(0, static_cast<int>(std::floor(std::min({x[0], x[1], x[2]}))));
        int i1 = std::min(size - 1, static_cast<int>(std::ceil(std::max({x[0], x[1], x[2]}))));
        int j0 = std::max(0, static_cast<int>(std::floor(std::min({y[0], y[1], y[2]}))));
        int j1 = std::min(size - 1, static_cast<int>(std::ceil(std::max({y[0], y[1], y[2]}))));
        for (int j = j0; j <= j1; ++j)
          for (int i = i0; i <= i1; ++i) {
            float l0 = ((y[1] - y[2]) * (i - x[2]) + (x[2] - x[1]) * (j - y[2])) / den;
            float l1 = ((y[2] - y[0]) * (i - x[2]) + (x[0] - x[2]) * (j - y[2])) / den;
            float l2 = 1 - l0 - l1;
            if (l0 < 0 || l1 < 0 || l2 < 0) continue;
            float zz = l0 * z[0] + l1 * z[1] + l2 * z[2];
            size_t q = static_cast<size_t>(j) * size + i;
            if (zz <= zbuf[q]) continue;
            zbuf[q] = zz;
            uint8_t* px = &img[(static_cast<size_t>(j) * W + view * size + i) * 3];
            for (int k = 0; k < 3; ++k) px[k] = static_cast<uint8_t>(std::clamp(255.f * m.rgb[k] * shade, 0.f, 255.f));
          }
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

static void put_be32(std::string& s, uint32_t v) {
  for (int k = 3; k >= 0; --k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

void write_png(const std::string& path, const std::vector<uint8_t>& rgb, int width, int height) {
  std::string raw;
  raw.reserve(static_cast<size_t>(height) * (3 * width + 1));
  for (int y = 0; y < height; ++y) {
    raw.push_back(0);
    raw.append(reinterpret_cast<const char*>(&rgb[static_cast<size_t>(y) * width * 3]), 3 * static_cast<size_t>(width));
  }
  uLongf zlen = compressBound(raw.size());
  std::string z(zlen, '\0');
  compress2(reinterpret_cast<Bytef*>(&z[0]), &zlen, reinterpret_cast<const Bytef*>(raw.data()), raw.size(), 6);
  z.resize(zlen);
  std::string png("\x89PNG\r\n\x1a\n", 8);
  auto chunk = [&](const char* type, const std::string& data) {
    put_be32(png, static_cast<uint32_t>(data.size()));
    std::string td = std::string(type, 4) + data;
    png += td;
    put_be32(png, static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(td.data()), td.size())));
  };
  std::string ihdr;
  put_be32(ihdr, width);
  put_be32(ihdr, height);
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);
  chunk("IHDR", ihdr);
  chunk("IDAT", z);
  chunk("IEND", "");
  write_file_atomic(path, png);
}

void write_preview(const std::string& path, const std::vector<uint8_t>& rgb, int width, int height) {
  if (path.size() > 4 && path.substr(path.size() - 4) == ".png")
    write_png(path, rgb, width, height);
  else
    write_ppm(path, rgb, width, height);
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
