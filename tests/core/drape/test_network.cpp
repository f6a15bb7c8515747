// Draping network: shapes, canonical frame, equivariance, code projection.
#include <filesystem>

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/drape/network.h"
#include "core/drape/train.h"
#include "core/util/error.h"
#include "core/util/files.h"

namespace {

pd::DrapeConfig tiny_config() {
  return pd::parse_drape_config(R"({
    "name": "tiny", "code_dim": 8, "style_mlp": [32, 32], "width": 16, "output_hidden": 16,
    "block_types": {"A": [{"dim": 2, "grid": 16, "features": 8}, {"dim": 3, "grid": 8, "features": 8}]},
    "blocks": ["A", "A"]})",
                                "tiny config");
}

torch::Tensor body_like_cloud(int64_t B, int64_t N) {
  // A rough standing body: points in a box 0.5 x 1.7 x 0.3 m.
  return (torch::rand({B, N, 3}) - 0.5) * torch::tensor({0.5f, 1.7f, 0.3f}) + torch::tensor({0.0f, 0.9f, 0.0f});
}

TEST(DrapeNetwork, ShapesAtAnyPointCount) {
  torch::manual_seed(1);
  pd::DrapeNet net(tiny_config());
  for (int64_t N : {1, 100, 8192}) {
    torch::Tensor p = body_like_cloud(2, N);
    torch::Tensor out = net->forward(p, torch::randn({2, 8}));
    EXPECT_EQ(out.sizes(), p.sizes());
    EXPECT_TRUE(torch::isfinite(out).all().item<bool>());
  }
  EXPECT_THROW(net->forward(body_like_cloud(2, 10), torch::randn({2, 7})), std::exception);
  EXPECT_THROW(net->forward(torch::rand({2, 10, 2}), torch::randn({2, 8})), std::exception);
}

TEST(DrapeNetwork, CanonicalFrameRoundTrip) {
  torch::manual_seed(2);
  torch::Tensor p = body_like_cloud(3, 500);
  torch::Tensor orient = torch::randn({3, 3});
  orient[0].zero_();
  pd::CanonicalFrame f = pd::canonical_frame(p, orient);
  torch::Tensor c = f.to_canonical(p);
  EXPECT_LT((f.to_world(c) - p).abs().max().item<float>(), 1e-5);
  // Canonical points are centred and rotation only (distances preserved).
  EXPECT_LT(c.mean(1).abs().max().item<float>(), 1e-5);
  EXPECT_NEAR((c[1][0] - c[1][7]).norm().item<float>(), (p[1][0] - p[1][7]).norm().item<float>(), 1e-5);
  // Identity orientation: a pure translation.
  EXPECT_LT((c[0] - (p[0] - p[0].mean(0))).abs().max().item<float>(), 1e-5);
  // A body rotated by its global orientation maps to the same canonical cloud.
  torch::Tensor R = f.R;  // rotations of bodies 1, 2
  torch::Tensor rotated = torch::bmm(p, R.transpose(1, 2));
  torch::Tensor c2 = pd::canonical_frame(rotated, orient).to_canonical(rotated);
  EXPECT_LT((c2 - (p - p.mean(1, true))).abs().max().item<float>(), 1e-4);
}

TEST(DrapeNetwork, EquivariantToBodyTranslationAndRotation) {
  torch::manual_seed(3);
  pd::DrapeNet net(tiny_config());
  torch::NoGradGuard ng;
  torch::Tensor p = body_like_cloud(1, 2000);
  torch::Tensor z = torch::randn({1, 8});
  torch::Tensor orient = torch::zeros({1, 3});
  torch::Tensor out = pd::drape_world(net, p, orient, z);
  torch::Tensor shift = torch::tensor({0.7f, -0.2f, 3.0f}).view({1, 1, 3});
  torch::Tensor out2 = pd::drape_world(net, p + shift, orient, z);
  EXPECT_LT((out2 - (out + shift)).abs().max().item<float>(), 1e-4);
  // Rotating the body by its global orientation rotates the outfit.
  torch::Tensor aa = torch::tensor({{0.3f, 1.1f, -0.4f}});
  pd::CanonicalFrame f = pd::canonical_frame(p, aa);
  torch::Tensor pr = torch::bmm(p, f.R.transpose(1, 2));
  torch::Tensor out3 = pd::drape_world(net, pr, aa, z);
  torch::Tensor expect = torch::bmm(out - p.mean(1, true), f.R.transpose(1, 2)) + pr.mean(1, true);
  EXPECT_LT((out3 - expect).abs().max().item<float>(), 1e-3);
}

TEST(DrapeNetwork, CodesOutsideTheBallAreClipped) {
  torch::manual_seed(4);
  torch::Tensor z = torch::zeros({2, 8});
  z[0][0] = 3.0f;
  z[0][3] = 4.0f;
  z[1][0] = 0.1f;
  z[1][1] = 0.2f;
  torch::Tensor pz = pd::project_to_unit_ball(z);
  EXPECT_NEAR(pz[0].norm().item<float>(), 1.0f, 1e-6);
  EXPECT_LT((pz[1] - z[1]).abs().max().item<float>(), 1e-7);  // inside: unchanged
  pd::DrapeNet net(tiny_config());
  torch::NoGradGuard ng;
  torch::Tensor p = body_like_cloud(1, 300);
  torch::Tensor a = net->forward(p, z.narrow(0, 0, 1));
  torch::Tensor b = net->forward(p, z.narrow(0, 0, 1) * 10);
  torch::Tensor c = net->forward(p, pz.narrow(0, 0, 1));
  EXPECT_LT((a - b).abs().max().item<float>(), 1e-5);
  EXPECT_LT((a - c).abs().max().item<float>(), 1e-5);
  // ... while different codes inside the ball give different outfits.
  torch::Tensor d = net->forward(p, z.narrow(0, 1, 1));
  EXPECT_GT((a - d).abs().max().item<float>(), 1e-5);
}

// Growth: tiny's two blocks plus a third. With gain 0 the grown network drapes exactly like the
// source; with a small gain it stays close, and the new block's weights get gradients.
TEST(DrapeNetwork, GrowFromAppendsBlocksThatStartNearlySilent) {
  torch::manual_seed(3);
  pd::DrapeNet src(tiny_config());
  {
    torch::NoGradGuard ng;  // a source that does something: the fresh output head is near identity
    for (auto& p : src->parameters()) p.add_(torch::randn_like(p) * 0.2);
  }
  const auto grown_config = [](const std::string& appended) {
    return pd::parse_drape_config(R"({
      "name": "tiny_grown", "code_dim": 8, "style_mlp": [32, 32], "width": 16, "output_hidden": 16,
      "block_types": {"A": [{"dim": 2, "grid": 16, "features": 8}, {"dim": 3, "grid": 8, "features": 8}],
                      "B": [{"dim": 2, "grid": 8, "features": 4}]},
      "blocks": ["A", "A", )" + appended + "]}",
                                  "grown config");
  };
  const torch::Tensor p = body_like_cloud(2, 500), z = torch::randn({2, 8}) * 0.5;
  torch::NoGradGuard ng;
  const torch::Tensor ref = src->forward(p, z);
  const double moved = (ref - p).abs().mean().item<double>();
  ASSERT_GT(moved, 1e-3);

  // A block appended with gain 0 leaves the output as it was. The fused inference path matches the
  // source to float rounding; the autograd path sums in another order (AdaIN before the splat, not
  // folded into it; another thread split), about 4e-5 here at most, while even the 0.1-gain block
  // below moves points by ~1e-2.
  pd::DrapeNet exact(grown_config("\"B\""));
  exact->grow_from(*src, 0.0f, "test");
  EXPECT_TRUE(torch::allclose(exact->forward(p, z), ref, 1e-4, 1e-5));
  exact->set_force_autograd_path(true);
  EXPECT_LT((exact->forward(p, z) - ref).abs().max().item<double>(), 2e-4);

  pd::DrapeNet grown(grown_config("\"B\", \"A\""));
  grown->grow_from(*src, 0.1f, "test");
  const double diff = (grown->forward(p, z) - ref).abs().mean().item<double>();
  EXPECT_GT(diff, 0);
  EXPECT_LT(diff, 0.5 * moved);
  {
    torch::AutoGradMode on(true);
    grown->forward(p, z).pow(2).sum().backward();
  }
  for (const char* name : {"b2_union_w", "b2_kv_w", "b3_union_w"}) {
    const torch::Tensor g = grown->named_parameters()[name].grad();
    ASSERT_TRUE(g.defined()) << name;
    EXPECT_GT(g.abs().sum().item<double>(), 0) << name;
  }

  // Not the source with blocks appended: another first block, or another width.
  pd::DrapeNet other(pd::parse_drape_config(R"({
      "name": "reordered", "code_dim": 8, "style_mlp": [32, 32], "width": 16, "output_hidden": 16,
      "block_types": {"A": [{"dim": 2, "grid": 16, "features": 8}, {"dim": 3, "grid": 8, "features": 8}],
                      "B": [{"dim": 2, "grid": 8, "features": 4}]},
      "blocks": ["B", "A", "A"]})", "reordered"));
  try {
    other->grow_from(*src, 0.1f, "--init small.pt");
    FAIL() << "expected an error";
  } catch (const pd::Error& e) {
    EXPECT_NE(std::string(e.what()).find("--init small.pt"), std::string::npos) << e.what();
  }
  pd::DrapeNet smaller(pd::parse_drape_config(R"({"name": "one", "code_dim": 8, "style_mlp": [32, 32], "width": 16,
      "output_hidden": 16, "block_types": {"A": [{"dim": 2, "grid": 16, "features": 8}, {"dim": 3, "grid": 8, "features": 8}]},
      "blocks": ["A"]})", "one block"));
  EXPECT_THROW(smaller->grow_from(*src, 0.1f, "test"), pd::Error);
}

TEST(DrapeNetwork, ShippedConfigsParse) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(pd::asset_path("configs"))) {
    const std::string name = e.path().filename().string();
    if (name.rfind("drape_", 0) != 0 || e.path().extension() != ".json") continue;
    pd::DrapeConfig c = pd::load_drape_config(e.path().string());
    EXPECT_FALSE(c.blocks.empty()) << name;
    EXPECT_NO_THROW(pd::parse_train_options(c.json, name)) << name;
    ++n;
  }
  EXPECT_GE(n, 2);  // drape_fast and drape_paper at least
  EXPECT_THROW(pd::parse_drape_config("{\"blocks\": [\"X\"]}", "bad"), std::exception);
  EXPECT_THROW(pd::parse_drape_config("{nope", "bad"), std::exception);
}

}  // namespace

namespace {
// The outfit fit differentiates by the codes with every parameter frozen. The
// network then runs its fused code-gradient path (a hand-written backward); the
// autograd path with frozen weights skips the gradients nobody asks for. Both
// must give the code gradient of a full backward (a skip keyed to the wrong
// input would drop a term in the frozen case only), and the same output.
TEST(DrapeNetwork, CodeOnlyGradientEqualsFullBackward) {
  torch::manual_seed(7);
  pd::DrapeNet net(tiny_config());
  {
    torch::NoGradGuard ng;  // non-zero key offsets, so the keys carry code gradient too
    for (auto& kv : net->named_parameters())
      if (kv.key().find("offset_scale") != std::string::npos) kv.value().fill_(0.3);
  }
  // B = 3 runs the samples on separate threads; N > 4096 takes the splat's
  // multi-threaded branch when a single sample runs.
  for (int64_t B : {1, 3}) {
    SCOPED_TRACE("batch " + std::to_string(B));
    torch::Tensor p = body_like_cloud(B, 5000);
    torch::Tensor w = torch::randn({B, 5000, 3});
    torch::Tensor codes0 = torch::randn({B, 8}) * 0.4;
    torch::Tensor out_full, out_fused;
    auto code_grad = [&](bool params_need_grad, bool force_autograd, torch::Tensor* out) {
      for (auto& q : net->parameters()) q.set_requires_grad(params_need_grad);
      net->set_force_autograd_path(force_autograd);
      torch::Tensor z = codes0.clone().set_requires_grad(true);
      torch::Tensor o = net->forward(p, z);
      (o * w).sum().backward();
      net->set_force_autograd_path(false);
      if (out) *out = o.detach();
      return z.grad().clone();
    };
    torch::Tensor full = code_grad(true, false, &out_full);
    torch::Tensor frozen = code_grad(false, true, nullptr);
    torch::Tensor fused = code_grad(false, false, &out_fused);
    const float scale = 1.0f + full.abs().max().item<float>();
    ASSERT_GT(full.abs().max().item<float>(), 0.0f);
    EXPECT_LT((full - frozen).abs().max().item<float>(), 1e-5f * scale);
    EXPECT_LT((full - fused).abs().max().item<float>(), 1e-4f * scale);
    EXPECT_LT((out_full - out_fused).abs().max().item<float>(), 1e-4f);
  }
  for (auto& q : net->parameters()) q.set_requires_grad(true);
}

TEST(DrapeNetwork, FusedInferenceMatchesDifferentiablePath) {
  torch::manual_seed(5);
  pd::DrapeConfig c = tiny_config();
  pd::DrapeNet net(c);
  // Non-trivial key transforms and offsets.
  {
    torch::NoGradGuard ng;
    for (auto& kv : net->named_parameters())
      if (kv.key().find("offset_scale") != std::string::npos) kv.value().fill_(0.2f);
  }
  torch::Tensor p = body_like_cloud(2, 5000);
  torch::Tensor z = torch::randn({2, 8}) * 0.5;
  torch::NoGradGuard ng;
  torch::Tensor fast = net->forward(p, z);
  net->set_force_autograd_path(true);
  torch::Tensor ref = net->forward(p, z);
  net->set_force_autograd_path(false);
  EXPECT_LT((fast - ref).abs().max().item<float>(), 1e-4);
}
}  // namespace
