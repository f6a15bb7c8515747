// Outfit point colours (see point_colors.h).
#include "core/export/point_colors.h"

#include "core/drape/outfit_sliders.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "core/appearance/neural_render.h"
#include "core/drape/model_file.h"
#include "core/export/point_normals.h"
#include "core/fit/visibility.h"
#include "core/garment/templates.h"
#include "core/util/error.h"

namespace pd {

std::array<uint8_t, 3> outfit_class_color(const std::string& c) {
  // One hue per class (the two-piece outfits take their top's hue, darker).
  static const std::vector<std::pair<std::string, std::array<uint8_t, 3>>> k = {
      {"skirt", {196, 62, 88}},        {"dress", {150, 72, 170}},      {"tshirt", {54, 132, 196}},
      {"top", {40, 160, 150}},         {"trousers", {70, 86, 120}},    {"shorts", {214, 140, 52}},
      {"jumpsuit", {96, 140, 60}},     {"tshirt+skirt", {40, 100, 150}}, {"top+trousers", {30, 120, 112}},
      {"tshirt+shorts", {44, 110, 170}}, {"top+skirt", {34, 136, 128}}, {"gown", {112, 44, 132}},
      {"coat+trousers", {132, 96, 60}}};
  for (const auto& [name, rgb] : k)
    if (name == c) return rgb;
  return {170, 170, 170};
}

std::string outfit_class_in_model(const std::string& model_path, const std::vector<float>& code) {
  const std::string path = model_path.empty() ? default_drape_model_path() : model_path;
  if (!std::filesystem::is_regular_file(path) || std::filesystem::path(path).extension() == ".json") return "";
  DrapeModel m = load_drape_model(path);
  if (!m.codes.defined() || m.codes.size(0) == 0 || m.outfit_classes.size() != size_t(m.codes.size(0)) ||
      m.codes.size(1) != int64_t(code.size()))
    return "";
  const torch::Tensor c = m.codes.contiguous().to(torch::kFloat32);
  const std::vector<float> codes(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  return nearest_outfit_class(codes, m.outfit_classes, code);  // the one class lookup (k nearest)
}

AppearanceColors appearance_point_colors(const std::string& appearance_path, const std::string& body_path,
                                         const std::string& drape_model, const BodyParams& params, int views,
                                         int size) {
  if (views < 1 || size < 16) throw_error("appearance colours", "need at least 1 view of at least 16 px");
  torch::NoGradGuard ng;
  AppearanceRenderer r(appearance_path, body_path, drape_model);
  if (!r.appearance().point_descriptors.defined())
    throw_error(appearance_path, "is a body-only appearance (no outfit point descriptors) and cannot colour points");
  const NeuralScene scene = r.scene(params);
  const PosedBody posed = r.body().pose(params);
  const std::vector<float>& pts = scene.points;
  const size_t N = pts.size() / 3;
  const std::vector<float> normals = estimate_normals(pts, 12, outward_from_body(pts, posed.vertices, posed.normals));
  // Framing: the posed body's bounding box.
  std::array<double, 3> lo{1e9, 1e9, 1e9}, hi{-1e9, -1e9, -1e9};
  for (size_t i = 0; i < posed.vertices.size(); ++i) {
    lo[i % 3] = std::min<double>(lo[i % 3], posed.vertices[i]);
    hi[i % 3] = std::max<double>(hi[i % 3], posed.vertices[i]);
  }
  const std::array<double, 3> centre{(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  const std::vector<unsigned>& faces = r.body().faces();

  std::vector<double> sum(3 * N, 0.0);
  std::vector<int> count(N, 0);
  for (int k = 0; k < views; ++k) {
    const Camera cam = Camera::orbit_view(size, size, centre, extent, 360.0 * k / views);
    NeuralImages im = decode(r.appearance(), neural_input(r.appearance(), faces, scene, cam));
    if (!torch::isfinite(im.rgb).all().item<bool>()) throw_error(appearance_path, "the renderer produced non-finite values");
    const ImageU8 rgb = to_image(composite(im, std::array<float, 3>{1, 1, 1}));
    const DepthMap body_depth = rasterize_depth(posed.vertices, faces, cam);
    const std::vector<uint8_t> not_hidden = visible_points(pts, body_depth, cam);
    const ScreenPoints sp = project_points(cam, pts);
    DepthBuffer zbuf(size, size);
    for (size_t i = 0; i < N; ++i)
      if (sp.z[i] > 1e-3) raster_point(sp.u[i], sp.v[i], 1.5, size, size, [&](int, int, size_t px) {
          zbuf.test_and_set(px, float(sp.z[i]));
        });
    // Camera centre in the world: -R^T t.
    std::array<double, 3> eye{0, 0, 0};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) eye[a] -= cam.R[3 * b + a] * cam.t[b];
    for (size_t i = 0; i < N; ++i) {
      const int x = int(std::lround(sp.u[i])), y = int(std::lround(sp.v[i]));
      if (!not_hidden[i] || sp.z[i] <= 1e-3 || x < 0 || y < 0 || x >= size || y >= size) continue;
      if (sp.z[i] > zbuf.at(x, y) + 0.01) continue;
      double to_cam[3], len = 0, facing = 0;
      for (int d = 0; d < 3; ++d) {
        to_cam[d] = eye[d] - pts[3 * i + d];
        len += to_cam[d] * to_cam[d];
      }
      for (int d = 0; d < 3; ++d) facing += normals[3 * i + d] * to_cam[d] / std::sqrt(len);
      if (facing <= 0.1) continue;
      for (int c = 0; c < 3; ++c) sum[3 * i + c] += rgb.at(x, y, c);
      ++count[i];
    }
  }
  AppearanceColors out;
  out.points = pts;
  out.rgb.assign(3 * N, 170);
  out.seen.assign(N, 0);
  std::vector<float> seen_pts;
  std::vector<size_t> seen_ids;
  for (size_t i = 0; i < N; ++i)
    if (count[i] > 0) {
      out.seen[i] = 1;
      for (int c = 0; c < 3; ++c) out.rgb[3 * i + c] = uint8_t(std::lround(sum[3 * i + c] / count[i]));
      seen_ids.push_back(i);
      seen_pts.insert(seen_pts.end(), &pts[3 * i], &pts[3 * i] + 3);
    }
  if (!seen_ids.empty()) {
    PointIndex seen(seen_pts);
    std::vector<uint32_t> ids;
    std::vector<float> d2;
    for (size_t i = 0; i < N; ++i)
      if (!out.seen[i]) {
        seen.nearest(&pts[3 * i], 1, ids, d2);
        for (int c = 0; c < 3; ++c) out.rgb[3 * i + c] = out.rgb[3 * seen_ids[ids[0]] + c];
      }
  }
  return out;
}

}  // namespace pd
