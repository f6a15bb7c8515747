// The neural render of a captured look (see neural_render.h).
#include "core/appearance/neural_render.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/drape/model_file.h"
#include "core/fit/outfit_drape.h"
#include "core/util/error.h"

namespace pd {

torch::Tensor neural_input(const Appearance& a, const std::vector<unsigned>& body_faces, const NeuralScene& scene,
                           const Camera& camera) {
  BodyRaster br = raster_body(camera, scene.body_vertices, body_faces);
  PointRaster body = body_descriptor_image(br, a.body_descriptors);
  PointRaster points;
  if (a.point_descriptors.defined() && !scene.points.empty())
    points = rasterize_points(camera, scene.points, a.point_descriptors, &br.depth, a.raster);
  torch::Tensor x = renderer_input(points, body);  // (H,W,C)
  return x.permute({2, 0, 1}).unsqueeze(0);         // (1,C,H,W), channels-last memory
}

NeuralImages decode(const Appearance& a, const torch::Tensor& input) {
  NeuralRenderer renderer = a.renderer;  // a handle to the same module (forward is not const)
  RendererOutput out = renderer->forward(input);
  NeuralImages im;
  im.rgb = (out.rgb + 1.0) * 0.5;
  im.mask = out.mask;
  return im;
}

torch::Tensor composite(const NeuralImages& im, const torch::Tensor& background) {
  torch::Tensor m = im.mask.narrow(1, 0, 1);
  return m * im.rgb + (1.0 - m) * background;
}

torch::Tensor composite(const NeuralImages& im, const std::array<float, 3>& bg) {
  torch::Tensor b = torch::tensor({bg[0], bg[1], bg[2]}).view({1, 3, 1, 1});
  return composite(im, b);
}

ImageU8 to_image(const torch::Tensor& rgb) {
  if (rgb.dim() != 4 || rgb.size(0) != 1 || rgb.size(1) != 3) throw_error("to_image", "expected a (1,3,H,W) tensor");
  torch::Tensor t = (rgb[0].permute({1, 2, 0}).clamp(0, 1) * 255.0 + 0.5).to(torch::kUInt8).contiguous();
  ImageU8 im;
  im.height = int(t.size(0));
  im.width = int(t.size(1));
  im.channels = 3;
  im.data.assign(t.data_ptr<uint8_t>(), t.data_ptr<uint8_t>() + t.numel());
  return im;
}

Mask to_mask(const torch::Tensor& mask) {
  if (mask.dim() != 4 || mask.size(0) != 1) throw_error("to_mask", "expected a (1,M,H,W) tensor");
  torch::Tensor t = (mask[0][0] > 0.5).to(torch::kUInt8).contiguous();
  Mask m;
  m.height = int(t.size(0));
  m.width = int(t.size(1));
  m.data.assign(t.data_ptr<uint8_t>(), t.data_ptr<uint8_t>() + t.numel());
  return m;
}

AppearanceRenderer::AppearanceRenderer(const std::string& path, const std::string& body_path,
                                       const std::string& drape_model) {
  const std::string bp = body_path.empty() ? default_body_path() : body_path;
  appearance_ = load_appearance(path, bp);
  appearance_.renderer->eval();
  appearance_.renderer->fold_batchnorm();  // inference only from here on
  body_ = std::make_unique<Body>(bp);
  drape_ = std::make_shared<OutfitModel>(load_outfit_model(drape_model, bp));
  if (appearance_.point_descriptors.defined()) {
    const std::string fp = std::filesystem::exists(drape_->source) ? body_fingerprint(drape_->source) : "";
    if (!appearance_.drape_fingerprint.empty() && fp != appearance_.drape_fingerprint)
      throw_error(path, "was captured with another draping model (fingerprint " + appearance_.drape_fingerprint +
                            ") than " + drape_->source + " (fingerprint " + fp + ")");
    if (int(appearance_.code.size()) != drape_->code_dim)
      throw_error(path, "outfit code has " + std::to_string(appearance_.code.size()) + " numbers; the draping model takes " +
                            std::to_string(drape_->code_dim));
  }
  if (appearance_.body_descriptors.size(0) != body_->num_vertices())
    throw_error(path, "body descriptors are for " + std::to_string(appearance_.body_descriptors.size(0)) +
                          " vertices; the body model has " + std::to_string(body_->num_vertices()));
}

AppearanceRenderer::~AppearanceRenderer() = default;

const Body& AppearanceRenderer::body() const { return *body_; }

double captured_pixels_per_metre(const Appearance& a) {
  const double ppm = a.capture.is_object() ? a.capture.value("pixels_per_metre", 0.0) : 0.0;
  if (std::isfinite(ppm) && ppm > 0) return ppm;
  const int width = a.capture.is_object() ? a.capture.value("width", 256) : 256;
  return 0.8 * std::max(32, width) / 1.7;
}

double scene_pixels_per_metre(const NeuralScene& s, const Camera& c) {
  const size_t n = s.body_vertices.size() / 3;
  if (n == 0) return 0;
  double m[3] = {0, 0, 0};
  for (size_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) m[d] += s.body_vertices[3 * i + d] / double(n);
  const double z = c.R[6] * m[0] + c.R[7] * m[1] + c.R[8] * m[2] + c.t[2];
  return z > 1e-3 ? c.fx / z : 0;
}

NeuralImages render_at_captured_scale(const Appearance& a, const std::vector<unsigned>& faces, const NeuralScene& s,
                                      const Camera& camera) {
  const double want = scene_pixels_per_metre(s, camera), have = captured_pixels_per_metre(a);
  const double k = want > 0 ? have / want : 1.0;
  if (k >= 0.8) return decode(a, neural_input(a, faces, s, camera));
  const int w = std::max(16, int(std::lround(camera.width * k))), h = std::max(16, int(std::lround(camera.height * k)));
  NeuralImages im = decode(a, neural_input(a, faces, s, camera.resized(w, h)));
  namespace F = torch::nn::functional;
  const auto up = F::InterpolateFuncOptions()
                      .size(std::vector<int64_t>{camera.height, camera.width})
                      .mode(torch::kBilinear)
                      .align_corners(false);
  im.rgb = F::interpolate(im.rgb, up).clamp(0, 1);
  im.mask = F::interpolate(im.mask, up).clamp(0, 1);
  return im;
}

NeuralScene AppearanceRenderer::scene(const BodyParams& params) const {
  NeuralScene s;
  s.body_vertices = body_->pose(params).vertices;
  if (appearance_.point_descriptors.defined()) s.points = drape_outfit(*drape_, *body_, params, appearance_.code);
  return s;
}

AppearanceRenderer::Frame AppearanceRenderer::render(const BodyParams& params, const Camera& camera,
                                                     const std::array<float, 3>& background) const {
  torch::NoGradGuard ng;
  NeuralScene s = scene(params);
  NeuralImages im = render_at_captured_scale(appearance_, body_->faces(), s, camera);
  if (!torch::isfinite(im.rgb).all().item<bool>() || !torch::isfinite(im.mask).all().item<bool>())
    throw_error("neural render", "the renderer produced non-finite values");
  Frame f;
  f.rgb = to_image(composite(im, background));
  f.person = to_mask(im.mask.narrow(1, 0, 1));
  if (im.mask.size(1) > 1) f.cloth = to_mask(im.mask.narrow(1, 1, 1));
  return f;
}

}  // namespace pd
