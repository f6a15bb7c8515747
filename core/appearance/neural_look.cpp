// The torch-free facade of the neural render (see neural_look.h).
#include "core/appearance/neural_look.h"

#include <chrono>
#include <cmath>
#include <mutex>

#include "core/appearance/neural_render.h"
#include "core/drape/drape.h"
#include "core/drape/model_file.h"
#include "core/fit/outfit_drape.h"
#include "core/util/error.h"

namespace pd {

namespace {
ImageU8 alpha_image(const torch::Tensor& m) {  // (1,1,H,W) in [0,1] -> 8-bit, 1 channel
  torch::Tensor t = (m[0][0].clamp(0, 1) * 255.0 + 0.5).to(torch::kUInt8).contiguous();
  ImageU8 im;
  im.height = int(t.size(0));
  im.width = int(t.size(1));
  im.channels = 1;
  im.data.assign(t.data_ptr<uint8_t>(), t.data_ptr<uint8_t>() + t.numel());
  return im;
}
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

struct NeuralLook::PosedScene {
  const void* owner = nullptr;  // the Impl that posed it
  BodyParams params;
  NeuralScene scene;
};

struct NeuralLook::Impl {
  std::string path;
  std::unique_ptr<AppearanceRenderer> renderer;
  // The outfit is draped here through pd::Draper on the plain C++ pose (body.h, equal to the
  // torch LBS to 1e-4): the same network as AppearanceRenderer::scene without a second, torch,
  // posing of the body - the live view re-drapes on every slider move.
  Draper draper;
  mutable std::mutex pose_mutex;    // the draper and the last pose
  mutable std::mutex render_mutex;  // the renderer's forward
  mutable std::shared_ptr<const PosedScene> last;
};

NeuralLook::NeuralLook() : impl_(std::make_unique<Impl>()) {}
NeuralLook::~NeuralLook() = default;
NeuralLook::NeuralLook(NeuralLook&&) noexcept = default;
NeuralLook& NeuralLook::operator=(NeuralLook&&) noexcept = default;

void NeuralLook::load(const std::string& appearance_path, const std::string& body_path, const std::string& drape_model) {
  if (appearance_path.empty()) throw_error("appearance", "no appearance file given");
  auto r = std::make_unique<AppearanceRenderer>(appearance_path, body_path, drape_model);
  Draper d;
  if (r->appearance().point_descriptors.defined()) d.load(drape_model, body_path);
  std::scoped_lock lock(impl_->pose_mutex, impl_->render_mutex);
  impl_->renderer = std::move(r);
  impl_->draper = std::move(d);
  impl_->path = appearance_path;
  impl_->last.reset();
}

bool NeuralLook::loaded() const { return impl_ && impl_->renderer != nullptr; }
const std::string& NeuralLook::path() const { return impl_->path; }

std::array<float, 10> NeuralLook::betas() const {
  std::array<float, 10> b{};
  if (!loaded()) return b;
  const auto& v = impl_->renderer->appearance().betas;
  for (size_t i = 0; i < v.size() && i < b.size(); ++i) b[i] = v[i];
  return b;
}

bool NeuralLook::has_points() const { return loaded() && impl_->renderer->appearance().point_descriptors.defined(); }

int NeuralLook::descriptor_channels() const {
  return loaded() ? int(impl_->renderer->appearance().body_descriptors.size(1)) : 0;
}

NeuralLook::Frame NeuralLook::render(const BodyParams& params, const Camera& camera) const {
  return render(pose(params), camera);
}

NeuralLook::Posed NeuralLook::pose(const BodyParams& params) const {
  if (!loaded()) throw_error("neural render", "no appearance loaded");
  std::lock_guard<std::mutex> lock(impl_->pose_mutex);
  const std::shared_ptr<const PosedScene>& last = impl_->last;
  if (last && last->params.pose == params.pose && last->params.betas == params.betas && last->params.trans == params.trans)
    return {last, 0.0};
  torch::NoGradGuard ng;
  const auto t0 = std::chrono::steady_clock::now();
  const Body& body = impl_->renderer->body();
  PosedBody posed = body.pose(params);
  auto ps = std::make_shared<PosedScene>();
  ps->owner = impl_.get();
  ps->params = params;
  if (impl_->draper.loaded()) {
    ps->scene.points = impl_->draper.drape(impl_->renderer->appearance().code, body.drape_points(posed),
                                           {params.pose[0], params.pose[1], params.pose[2]});
  }
  ps->scene.body_vertices = std::move(posed.vertices);
  impl_->last = ps;
  return {std::move(ps), ms_since(t0)};
}

NeuralLook::Frame NeuralLook::render(const Posed& posed, const Camera& camera) const {
  if (!loaded()) throw_error("neural render", "no appearance loaded");
  if (!posed.scene || posed.scene->owner != impl_.get())
    throw_error("neural render", "the pose was made by another appearance (pose it again)");
  if (camera.width < 8 || camera.height < 8 || camera.width > 4096 || camera.height > 4096)
    throw_error("neural render", "image size " + std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                                     " outside 8..4096 pixels");
  std::lock_guard<std::mutex> lock(impl_->render_mutex);
  torch::NoGradGuard ng;
  Frame f;
  f.drape_ms = posed.drape_ms;
  const auto t0 = std::chrono::steady_clock::now();
  const Appearance& a = impl_->renderer->appearance();
  NeuralImages im = render_at_captured_scale(a, impl_->renderer->body().faces(), posed.scene->scene, camera);
  if (!torch::isfinite(im.rgb).all().item<bool>() || !torch::isfinite(im.mask).all().item<bool>())
    throw_error("neural render", "the renderer produced non-finite values");
  f.rgb = to_image(im.rgb);
  f.person = alpha_image(im.mask.narrow(1, 0, 1));
  if (im.mask.size(1) > 1) f.cloth = alpha_image(im.mask.narrow(1, 1, 1));
  f.render_ms = ms_since(t0);
  return f;
}

void write_prior_appearance(const std::string& path, unsigned seed) {
  Appearance a;
  a.renderer = load_renderer(default_renderer_prior_path(), &a.renderer_config);
  const int p = a.renderer_config.in_channels - 2;  // descriptors + coverage + body/point flag
  const Body body(default_body_path());
  const DrapeModel dm = load_drape_model(default_drape_model_path());
  if (dm.codes.size(0) < 1) throw_error(default_drape_model_path(), "has no training codes");
  torch::Tensor c = dm.codes[0].contiguous();
  a.code.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  a.betas.assign(10, 0.0f);
  a.body_fingerprint = body_fingerprint(default_body_path());
  a.body_name = "default.npz";
  a.drape_fingerprint = body_fingerprint(default_drape_model_path());
  const std::vector<float> pts = drape_outfit(load_outfit_model("", default_body_path()), body, pose_preset("a-pose"), a.code);
  torch::manual_seed(seed);
  a.point_descriptors = torch::randn({int64_t(pts.size() / 3), p});
  a.body_descriptors = torch::randn({body.num_vertices(), p}) * 0.5;
  a.capture = {{"source", "renderer prior, random descriptors"}};
  save_appearance(a, path);
}

ImageU8 composite_person(const NeuralLook::Frame& f, const std::array<uint8_t, 3>& bg) {
  ImageU8 out = f.rgb;
  const size_t n = size_t(f.rgb.width) * f.rgb.height;
  if (f.person.data.size() != n) throw_error("composite_person", "mask and image sizes differ");
  for (size_t i = 0; i < n; ++i) {
    const int a = f.person.data[i];
    for (int c = 0; c < 3; ++c) out.data[3 * i + c] = uint8_t((f.rgb.data[3 * i + c] * a + bg[c] * (255 - a) + 127) / 255);
  }
  return out;
}

ImageU8 neural_rgba(const NeuralLook::Frame& f, bool cloth) {
  const ImageU8& m = cloth && !f.cloth.empty() ? f.cloth : f.person;
  const size_t n = size_t(f.rgb.width) * f.rgb.height;
  if (m.data.size() != n) throw_error("neural_rgba", "mask and image sizes differ");
  ImageU8 out;
  out.width = f.rgb.width;
  out.height = f.rgb.height;
  out.channels = 4;
  out.data.resize(n * 4);
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) out.data[4 * i + c] = f.rgb.data[3 * i + c];
    out.data[4 * i + 3] = m.data[i];
  }
  return out;
}

}  // namespace pd
