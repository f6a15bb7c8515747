// Appearance files and renderer priors at the archive layer (core/appearance/
// appearance_archive.h), with a small stand-in module as the renderer: round trips, corrupt,
// foreign and other-version files, wrong shapes, another body model, nothing saved from NaN.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/appearance/appearance_archive.h"
#include "core/appearance/appearance_file.h"
#include "core/appearance/neural_render.h"
#include "core/body/body.h"
#include "core/geom/camera.h"
#include "core/drape/model_file.h"
#include "core/drape/network.h"
#include "core/io/torch_archive.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/core/appearance/appearance_test_util.h"
#include "tests/temp_dir.h"

namespace {

namespace fs = std::filesystem;

// Stand-in renderer: nested names ("head.0.weight"), BatchNorm buffers (float and int64).
struct ToyRendererImpl : torch::nn::Module {
  torch::nn::Conv2d conv{nullptr};
  torch::nn::BatchNorm2d bn{nullptr};
  torch::nn::Sequential head{nullptr};
  explicit ToyRendererImpl(int in_channels) {
    conv = register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(in_channels, 4, 3)));
    bn = register_module("bn", torch::nn::BatchNorm2d(4));
    head = register_module("head", torch::nn::Sequential(torch::nn::Conv2d(torch::nn::Conv2dOptions(4, 3, 1))));
  }
  torch::Tensor forward(const torch::Tensor& x) { return head->forward(bn->forward(conv->forward(x))); }
};
TORCH_MODULE(ToyRenderer);

// A toy renderer with trained-looking state: random weights, BatchNorm statistics updated.
ToyRenderer trained_toy(int in_channels, uint64_t seed) {
  torch::manual_seed(seed);
  ToyRenderer r(in_channels);
  r->train();
  torch::NoGradGuard ng;
  for (int i = 0; i < 3; ++i) r->forward(torch::rand({2, in_channels, 8, 8}) * 3 + 1);
  return r;
}

void expect_modules_equal(const torch::nn::Module& a, const torch::nn::Module& b) {
  auto pa = a.named_parameters(), pb = b.named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (const auto& p : pa) EXPECT_TRUE(torch::equal(p.value(), pb[p.key()])) << p.key();
  auto ba = a.named_buffers(), bb = b.named_buffers();
  ASSERT_EQ(ba.size(), bb.size());
  for (const auto& x : ba) EXPECT_TRUE(torch::equal(x.value(), bb[x.key()])) << x.key();
}

struct Fixture {
  TempDir tmp{"pd_appearance_file_test"};
  std::string body_a, body_b;
  Fixture() {
    body_a = (tmp.dir / "body_a.npz").string();
    body_b = (tmp.dir / "body_b.npz").string();
    pd::write_file_atomic(body_a, "body A bytes");
    pd::write_file_atomic(body_b, pd::read_file(pd::default_body_path()));
  }
  std::string path(const std::string& name) const { return (tmp.dir / name).string(); }

  pd::Appearance appearance(bool with_points = true) const {
    torch::manual_seed(5);
    pd::Appearance a;
    if (with_points) a.point_descriptors = torch::randn({50, 6});
    a.body_descriptors = torch::randn({30, 6});
    a.code = {0.1f, -0.2f, 0.3f, 0.0f, 0.5f};
    a.betas = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    a.raster.radius_px = 2.0;
    a.raster.max_per_pixel = 4;
    a.raster.opacity = 0.8;
    a.raster.occlusion_eps = 0.02;
    a.body_fingerprint = pd::body_fingerprint(body_a);
    a.body_name = "body_a.npz";
    a.drape_fingerprint = "0123456789abcdef";
    a.capture = {{"folder", "dress_3"}, {"frames", 120}, {"size", 256}};
    a.training = {{"seed", 7}, {"ssim", {0.5, 0.9}}};
    return a;
  }
};

const nlohmann::json kToyConfig = {{"version", 1}, {"name", "toy"}, {"in_channels", 8}};

pd::Appearance read(const std::string& path, const std::string& body = "", nlohmann::json* config = nullptr) {
  torch::serialize::InputArchive ar;
  return pd::read_appearance_archive(path, body, ar, config);
}

TEST(AppearanceFile, RoundTripKeepsTensorsMetaAndRenderer) {
  Fixture fx;
  const pd::Appearance a = fx.appearance();
  ToyRenderer r = trained_toy(8, 1);
  const std::string path = fx.path("look.pt");
  pd::write_appearance_archive(a, *r, kToyConfig, path);

  torch::serialize::InputArchive ar;
  nlohmann::json config;
  const pd::Appearance b = pd::read_appearance_archive(path, fx.body_a, ar, &config);
  EXPECT_TRUE(torch::equal(a.point_descriptors, b.point_descriptors));
  EXPECT_TRUE(torch::equal(a.body_descriptors, b.body_descriptors));
  EXPECT_EQ(a.code, b.code);
  EXPECT_EQ(a.betas, b.betas);
  EXPECT_EQ(b.raster.radius_px, 2.0);
  EXPECT_EQ(b.raster.max_per_pixel, 4);
  EXPECT_EQ(b.raster.opacity, 0.8);
  EXPECT_EQ(b.raster.occlusion_eps, 0.02);
  EXPECT_EQ(b.body_fingerprint, a.body_fingerprint);
  EXPECT_EQ(b.body_name, "body_a.npz");
  EXPECT_EQ(b.drape_fingerprint, a.drape_fingerprint);
  EXPECT_EQ(b.capture, a.capture);
  EXPECT_EQ(b.training, a.training);
  EXPECT_EQ(config, kToyConfig);
  EXPECT_FALSE(b.renderer);  // built by load_appearance from the config, not here

  ToyRenderer fresh(8);  // other initial weights, default BatchNorm statistics
  pd::load_module_tensors(ar, "renderer.", *fresh, path);
  expect_modules_equal(*r, *fresh);
  r->eval();
  fresh->eval();
  torch::NoGradGuard ng;
  torch::Tensor x = torch::rand({1, 8, 6, 6});
  EXPECT_TRUE(torch::equal(r->forward(x), fresh->forward(x)));

  // The body-only baseline: no point descriptors.
  const pd::Appearance base = fx.appearance(false);
  pd::write_appearance_archive(base, *r, kToyConfig, fx.path("baseline.pt"));
  const pd::Appearance c = read(fx.path("baseline.pt"));
  EXPECT_FALSE(c.point_descriptors.defined());
  EXPECT_TRUE(torch::equal(c.body_descriptors, base.body_descriptors));
}

TEST(AppearanceFile, RendererPriorRoundTripAndKinds) {
  Fixture fx;
  ToyRenderer r = trained_toy(8, 2);
  const nlohmann::json training = {{"captures", 12}, {"hours", 1.5}};
  pd::write_renderer_archive(*r, kToyConfig, training, fx.path("prior.pt"));
  torch::serialize::InputArchive ar;
  EXPECT_EQ(pd::read_renderer_archive(fx.path("prior.pt"), ar), kToyConfig);
  ToyRenderer fresh(8);
  pd::load_module_tensors(ar, "renderer.", *fresh, fx.path("prior.pt"));
  expect_modules_equal(*r, *fresh);

  // An appearance file also serves as a renderer (its renderer); a prior is not an appearance.
  pd::write_appearance_archive(fx.appearance(), *r, kToyConfig, fx.path("look.pt"));
  torch::serialize::InputArchive ar2;
  EXPECT_EQ(pd::read_renderer_archive(fx.path("look.pt"), ar2), kToyConfig);
  expect_error([&] { read(fx.path("prior.pt")); }, {"prior.pt", "not a PointDrape appearance file", "pointdrape-renderer"});
  EXPECT_EQ(fs::path(pd::default_renderer_prior_path()).filename(), "renderer_prior.pt");
}

TEST(AppearanceFile, CorruptForeignAndOtherVersionFilesAreErrors) {
  Fixture fx;
  ToyRenderer r = trained_toy(8, 3);
  const std::string good = fx.path("look.pt");
  pd::write_appearance_archive(fx.appearance(), *r, kToyConfig, good);
  const std::string bytes = pd::read_file(good);

  expect_error([&] { read(fx.path("missing.pt")); }, {"missing.pt", "not found"});
  pd::write_file_atomic(fx.path("truncated.pt"), bytes.substr(0, bytes.size() / 2));
  expect_error([&] { read(fx.path("truncated.pt")); }, {"truncated.pt", "appearance file"});
  std::string random(4096, '\0');
  for (size_t i = 0; i < random.size(); ++i) random[i] = char((i * 2654435761u) >> 13);
  pd::write_file_atomic(fx.path("random.pt"), random);
  expect_error([&] { read(fx.path("random.pt")); }, {"random.pt", "not a PointDrape appearance file"});
  expect_error([&] { torch::serialize::InputArchive ar; pd::read_renderer_archive(fx.path("random.pt"), ar); },
               {"random.pt", "renderer file"});

  // A draping model file: a libtorch archive with a meta of another format.
  pd::DrapeModel dm = pd::make_drape_model(pd::parse_drape_config(R"({
    "name": "tiny", "code_dim": 8, "style_mlp": [32, 32], "width": 32, "output_hidden": 32,
    "block_types": {"A": [{"dim": 2, "grid": 16, "features": 8}, {"dim": 3, "grid": 8, "features": 8}]},
    "blocks": ["A", "A"]})", "tiny config"), 2, 0.1, 1);
  pd::save_drape_model(dm, fx.path("drape.pt"));
  expect_error([&] { read(fx.path("drape.pt")); }, {"drape.pt", "not a PointDrape appearance file", "pointdrape-drape-model"});

  // Another version; no version.
  auto with_meta = [&](const nlohmann::json& meta, const std::string& name) {
    torch::serialize::OutputArchive ar;
    ar.write("meta", pd::string_tensor(meta.dump()));
    pd::save_archive_atomic(ar, fx.path(name));
    return fx.path(name);
  };
  expect_error([&] { read(with_meta({{"kind", "pointdrape-appearance"}, {"version", 2}}, "v2.pt")); }, {"v2.pt", "version"});
  expect_error([&] { read(with_meta({{"kind", "pointdrape-appearance"}}, "v0.pt")); }, {"v0.pt", "version"});
  expect_error([&] { read(with_meta({{"kind", "pointdrape-appearance"}, {"version", 1}, {"raster", {}}}, "nothing.pt")); },
               {"nothing.pt"});
}

TEST(AppearanceFile, WrongShapesAreErrorsNamingTheTensor) {
  Fixture fx;
  ToyRenderer r = trained_toy(8, 4);
  pd::Appearance a = fx.appearance();
  const std::string path = fx.path("look.pt");
  pd::write_appearance_archive(a, *r, kToyConfig, path);
  // The renderer's tensors against a renderer of another shape.
  {
    torch::serialize::InputArchive ar;
    pd::read_appearance_archive(path, "", ar, nullptr);
    ToyRenderer other(5);
    expect_error([&] { pd::load_module_tensors(ar, "renderer.", *other, path); },
                 {"look.pt", "renderer.conv.weight", "[4, 5, 3, 3]", "[4, 8, 3, 3]"});
    ToyRenderer same(8);
    expect_error([&] { pd::load_module_tensors(ar, "net.", *same, path); }, {"look.pt", "net.conv.weight", "missing"});
  }
  // Tensors of a wrong shape in the file itself (written by hand).
  auto rewrite = [&](const std::string& key, const torch::Tensor& t, const std::string& name) {
    torch::serialize::InputArchive in;
    pd::load_archive(in, path, "appearance file");
    torch::serialize::OutputArchive out;
    for (const std::string& k : in.keys()) {
      torch::Tensor v;
      in.read(k, v);
      out.write(k, k == key ? t : v);
    }
    pd::save_archive_atomic(out, fx.path(name));
    return fx.path(name);
  };
  expect_error([&] { read(rewrite("betas", torch::zeros({9}), "betas.pt")); }, {"betas.pt", "betas", "[9]"});
  expect_error([&] { read(rewrite("code", torch::zeros({2, 3}), "code.pt")); }, {"code.pt", "code", "[2, 3]"});
  expect_error([&] { read(rewrite("body_descriptors", torch::zeros({30, 5}), "bd.pt")); }, {"bd.pt", "body_descriptors"});
  expect_error([&] { read(rewrite("point_descriptors", torch::zeros({50, 7}), "pd.pt")); },
               {"pd.pt", "point_descriptors", "[50, 7]"});
  expect_error([&] { read(rewrite("point_descriptors", torch::zeros({50, 6}, torch::kFloat64), "f64.pt")); },
               {"f64.pt", "point_descriptors", "float32"});
  // Inconsistent appearances are refused at saving.
  pd::Appearance bad = a;
  bad.point_descriptors = torch::zeros({50, 7});
  EXPECT_THROW(pd::write_appearance_archive(bad, *r, kToyConfig, fx.path("bad.pt")), pd::Error);
  bad = a;
  bad.betas.resize(9);
  EXPECT_THROW(pd::write_appearance_archive(bad, *r, kToyConfig, fx.path("bad.pt")), pd::Error);
  EXPECT_FALSE(fs::exists(fx.path("bad.pt")));
}

TEST(AppearanceFile, AnotherBodyModelIsAnErrorNamingBoth) {
  Fixture fx;
  ToyRenderer r = trained_toy(8, 5);
  const std::string path = fx.path("look.pt");
  pd::write_appearance_archive(fx.appearance(), *r, kToyConfig, path);
  EXPECT_NO_THROW(read(path, fx.body_a));
  expect_error([&] { read(path, fx.body_b); },
               {"look.pt", "another body model", "body_a.npz", pd::body_fingerprint(fx.body_a), fx.body_b,
                pd::body_fingerprint(fx.body_b)});
}

TEST(AppearanceFile, NonFiniteValuesAreNotSavedAndTheOldFileStays) {
  Fixture fx;
  ToyRenderer r = trained_toy(8, 6);
  const std::string path = fx.path("look.pt");
  pd::write_appearance_archive(fx.appearance(), *r, kToyConfig, path);
  const std::string before = pd::read_file(path);
  pd::Appearance a = fx.appearance();
  a.point_descriptors[3][2] = std::nanf("");
  expect_error([&] { pd::write_appearance_archive(a, *r, kToyConfig, path); }, {"point_descriptors", "NaN"});
  {
    torch::NoGradGuard ng;
    r->conv->weight[0][0][0][0] = std::numeric_limits<float>::infinity();
  }
  expect_error([&] { pd::write_appearance_archive(fx.appearance(), *r, kToyConfig, path); }, {"conv.weight"});
  expect_error([&] { pd::write_renderer_archive(*r, kToyConfig, {}, path); }, {"conv.weight"});
  EXPECT_EQ(pd::read_file(path), before);
}

TEST(AppearanceFile, RendererConfigIsStoredAsUsed) {
  pd::RendererConfig c;
  c.json = {{"version", 1}, {"name", "fast"}, {"in_channels", 18}, {"filters", {8, 16}}};
  c.in_channels = 10;  // changed in code after reading
  c.filters = {8, 16, 32};
  c.block = "gated";
  const nlohmann::json j = pd::renderer_config_json(c);
  EXPECT_EQ(j.value("name", ""), "fast");  // other keys kept
  EXPECT_EQ(j.at("in_channels"), 10);
  EXPECT_EQ(j.at("filters"), nlohmann::json({8, 16, 32}));
  EXPECT_EQ(j.at("block"), "gated");
  EXPECT_EQ(j.at("convs_per_block"), 2);
  EXPECT_EQ(j.at("mask_channels"), 2);
  EXPECT_EQ(pd::renderer_config_json(pd::RendererConfig{}).at("version"), 1);
}

}  // namespace

// The real renderer through save_appearance / load_appearance and save_renderer / load_renderer:
// the same outputs after the round trip (BatchNorm statistics included).
TEST(AppearanceFile, NeuralRendererRoundTripsThroughBothFiles) {
  Fixture fx;
  pd::RendererConfig cfg = pd::renderer_config_from_json(
      {{"version", 1}, {"in_channels", 8}, {"filters", {4, 8}}, {"mask_channels", 2}}, "test config");
  torch::manual_seed(3);
  pd::NeuralRenderer r(cfg);
  {  // move the BatchNorm running statistics away from their defaults
    torch::NoGradGuard ng;
    r->train();
    for (int i = 0; i < 3; ++i) r->forward(torch::rand({2, 8, 12, 12}));
  }
  r->eval();
  torch::NoGradGuard ng;
  const torch::Tensor x = torch::rand({1, 8, 12, 12});
  const pd::RendererOutput want = r->forward(x);

  pd::Appearance a = fx.appearance();
  a.renderer_config = cfg;
  a.renderer = r;
  pd::save_appearance(a, fx.path("look.pt"));
  pd::Appearance b = pd::load_appearance(fx.path("look.pt"), fx.body_a);
  b.renderer->eval();
  pd::RendererOutput got = b.renderer->forward(x);
  EXPECT_TRUE(torch::allclose(got.rgb, want.rgb, 1e-6, 1e-6));
  EXPECT_TRUE(torch::allclose(got.mask, want.mask, 1e-6, 1e-6));
  EXPECT_EQ(b.renderer_config.filters, cfg.filters);

  pd::save_renderer(r, cfg, {{"captures", 2}}, fx.path("prior.pt"));
  pd::RendererConfig cfg2;
  pd::NeuralRenderer p = pd::load_renderer(fx.path("prior.pt"), &cfg2);
  p->eval();
  EXPECT_TRUE(torch::allclose(p->forward(x).rgb, want.rgb, 1e-6, 1e-6));
  EXPECT_EQ(cfg2.in_channels, 8);

  // Descriptors that do not match the renderer's input (p + 2 channels) are refused.
  pd::Appearance bad = a;
  bad.point_descriptors = torch::randn({50, 5});
  bad.body_descriptors = torch::randn({30, 5});
  expect_error([&] { pd::save_appearance(bad, fx.path("bad.pt")); }, {"bad.pt"});
  EXPECT_FALSE(fs::exists(fx.path("bad.pt")));
}

// The shipped renderer prior (assets/models/renderer_prior.pt): a renderer file within the size
// budget, for the shipped renderer's input, that has learnt what a person is: shown only a body
// with random descriptors, its person mask follows the body's silhouette, which an untrained
// renderer of the same configuration does not.
TEST(RendererPrior, TheShippedPriorDrawsAPersonWhereTheBodyIs) {
  using namespace pd;
  const std::string path = default_renderer_prior_path();
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  EXPECT_LE(std::filesystem::file_size(path), 20u << 20);
  torch::manual_seed(3);
  RendererConfig rc;
  NeuralRenderer prior = load_renderer(path, &rc);
  EXPECT_EQ(rc.in_channels, load_renderer_config(asset_path("configs/renderer_fast.json")).in_channels);

  Body body(default_body_path());
  PosedBody posed = body.pose(BodyParams{});
  std::array<double, 3> lo{1e9, 1e9, 1e9}, hi{-1e9, -1e9, -1e9};
  for (size_t i = 0; i < posed.vertices.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], double(posed.vertices[i]));
    hi[i % 3] = std::max(hi[i % 3], double(posed.vertices[i]));
  }
  const std::array<double, 3> centre{(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
  const Camera cam = Camera::orbit_view(128, 128, centre, hi[1] - lo[1], 20.0);
  NeuralScene scene;
  scene.body_vertices = posed.vertices;

  auto silhouette_iou = [&](NeuralRenderer r, const RendererConfig& c) {
    torch::NoGradGuard ng;
    Appearance a;
    a.renderer = r;
    a.renderer_config = c;
    a.body_descriptors = torch::randn({body.num_vertices(), c.in_channels - 2});
    r->eval();
    torch::Tensor x = neural_input(a, body.faces(), scene, cam);
    NeuralImages im = decode(a, x);
    EXPECT_TRUE(torch::isfinite(im.rgb).all().item<bool>());
    torch::Tensor person = im.mask[0][0] > 0.5, body_cov = x[0][c.in_channels - 1] > 0.5;
    const double inter = (person & body_cov).sum().item<double>(), uni = (person | body_cov).sum().item<double>();
    EXPECT_GT(body_cov.sum().item<double>(), 500.0);  // the body fills part of the view
    return uni > 0 ? inter / uni : 0.0;
  };
  const double shipped = silhouette_iou(prior, rc);
  RendererConfig fresh_cfg = load_renderer_config(asset_path("configs/renderer_fast.json"));
  const double fresh = silhouette_iou(NeuralRenderer(fresh_cfg), fresh_cfg);
  EXPECT_GT(shipped, 0.8);
  EXPECT_LT(fresh, shipped - 0.2);
}

// A view closer than the capture's pixel scale is rendered at that scale and resized: the same
// image (up to resampling) as the capture-scale render enlarged, not a sparser splat of the
// points; a view at the capture's scale or coarser is rendered as it is.
TEST(RendererPrior, CloserViewsAreRenderedAtTheCapturedScale) {
  using namespace pd;
  torch::manual_seed(4);
  Appearance a;
  a.renderer = load_renderer(default_renderer_prior_path(), &a.renderer_config);
  a.renderer->eval();
  Body body(default_body_path());
  a.body_descriptors = torch::randn({body.num_vertices(), a.renderer_config.in_channels - 2});
  NeuralScene scene;
  scene.body_vertices = body.pose(BodyParams{}).vertices;
  const Camera small = Camera::orbit_view(96, 96, {0.0, -0.25, 0.0}, 2.0, 0.0);
  a.capture = {{"pixels_per_metre", scene_pixels_per_metre(scene, small)}};
  EXPECT_NEAR(captured_pixels_per_metre(a), scene_pixels_per_metre(scene, small), 1e-9);
  // The same view at 3x the pixels: 3x the pixel scale.
  Camera big = small;
  big.width = big.height = 288;
  big.fx *= 3;
  big.fy *= 3;
  big.cx = (small.cx + 0.5) * 3 - 0.5;
  big.cy = (small.cy + 0.5) * 3 - 0.5;
  EXPECT_NEAR(scene_pixels_per_metre(scene, big), 3 * scene_pixels_per_metre(scene, small), 1e-6);
  torch::NoGradGuard ng;
  const NeuralImages at_scale = render_at_captured_scale(a, body.faces(), scene, small);
  const NeuralImages closer = render_at_captured_scale(a, body.faces(), scene, big);
  ASSERT_EQ(closer.rgb.size(2), 288);
  ASSERT_EQ(closer.rgb.size(3), 288);
  namespace F = torch::nn::functional;
  const torch::Tensor enlarged = F::interpolate(
      at_scale.rgb, F::InterpolateFuncOptions().size(std::vector<int64_t>{288, 288}).mode(torch::kBilinear).align_corners(false));
  EXPECT_LT((closer.rgb - enlarged).abs().mean().item<double>(), 0.01);
  // At the capture's scale nothing is resampled.
  EXPECT_TRUE(torch::allclose(at_scale.rgb, decode(a, neural_input(a, body.faces(), scene, small)).rgb));
  // Without the key: 80% of the training width over 1.7 m.
  a.capture = {{"width", 256}};
  EXPECT_NEAR(captured_pixels_per_metre(a), 0.8 * 256 / 1.7, 1e-9);
}
