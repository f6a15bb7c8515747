// The U-Net renderer: output shapes and ranges at odd sizes, config errors, BatchNorm
// folding leaves eval outputs unchanged, the shipped configs load.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>

#include "core/appearance/renderer.h"
#include "core/util/error.h"

namespace pd {
namespace {

RendererConfig tiny(const std::string& block) {
  RendererConfig c;
  c.in_channels = 6;
  c.filters = {4, 8, 8};
  c.block = block;
  c.convs_per_level = {1, 2, 1};
  c.mask_channels = 2;
  return c;
}

TEST(Renderer, ShapesAndRangesAtOddSizes) {
  torch::manual_seed(0);
  for (const char* block : {"conv_bn_relu", "gated", "separable"}) {
    NeuralRenderer r(tiny(block));
    for (auto hw : {std::pair<int, int>{13, 21}, {8, 8}, {1, 3}}) {
      const torch::Tensor x = torch::randn({2, 6, hw.first, hw.second}) * 3;
      const RendererOutput o = r->forward(x);
      EXPECT_EQ(o.rgb.sizes(), (std::vector<int64_t>{2, 3, hw.first, hw.second})) << block;
      EXPECT_EQ(o.mask.sizes(), (std::vector<int64_t>{2, 2, hw.first, hw.second})) << block;
      EXPECT_LE(o.rgb.abs().max().item<float>(), 1.f);
      EXPECT_GT(o.mask.min().item<float>(), 0.f);
      EXPECT_LT(o.mask.max().item<float>(), 1.f);
      EXPECT_FALSE(o.rgb.isnan().any().item<bool>());
    }
    EXPECT_THROW(r->forward(torch::randn({1, 5, 8, 8})), Error);  // wrong channel count
    // A hand-made config carries its JSON, which reads back as the same config.
    const RendererConfig back = renderer_config_from_json(r->config().json, "saved");
    EXPECT_EQ(back.filters, tiny(block).filters);
    EXPECT_EQ(back.convs_per_level, tiny(block).convs_per_level);
    EXPECT_EQ(back.block, block);
  }
  RendererConfig bad = tiny("conv_bn_relu");
  bad.filters.clear();
  EXPECT_THROW(NeuralRenderer{bad}, Error);
}

TEST(Renderer, GradientsReachTheInput) {
  NeuralRenderer r(tiny("conv_bn_relu"));
  const torch::Tensor x = torch::randn({1, 6, 9, 11}).requires_grad_(true);
  const RendererOutput o = r->forward(x);
  const torch::Tensor g = torch::autograd::grad({o.rgb.sum() + o.mask.sum()}, {x})[0];
  EXPECT_GT(g.abs().sum().item<double>(), 0.0);
}

void expect_config_error(const nlohmann::json& j, const std::string& field) {
  try {
    renderer_config_from_json(j, "cfg.json");
    FAIL() << "expected pd::Error for " << j.dump();
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cfg.json"), std::string::npos) << msg;
    EXPECT_NE(msg.find(field), std::string::npos) << msg;
  }
}

TEST(Renderer, ConfigErrorsNameFileAndField) {
  expect_config_error({{"version", 1}, {"block", "resnet"}}, "block");
  expect_config_error({{"version", 1}, {"filters", nlohmann::json::array()}}, "filters");
  expect_config_error({{"version", 1}, {"in_channels", 0}}, "in_channels");
  expect_config_error({{"version", 1}, {"filters", {8, 16}}, {"convs_per_level", {1}}}, "convs_per_level");
  expect_config_error({{"version", 2}}, "version");
  expect_config_error({{"version", 1}, {"filters", "wide"}}, "filters");
  const std::string path = (std::filesystem::temp_directory_path() / "pd_renderer_bad.json").string();
  std::ofstream(path) << "{\"version\": 1, \"mask_channels\": 5}";
  try {
    load_renderer_config(path);
    FAIL() << "expected pd::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("mask_channels"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(Renderer, BatchNormFoldKeepsEvalOutputs) {
  torch::manual_seed(2);
  for (const char* block : {"conv_bn_relu", "gated", "separable"}) {
    NeuralRenderer r(tiny(block));
    {
      // Non-trivial BatchNorm statistics and affine parameters.
      torch::NoGradGuard ng;
      for (int i = 0; i < 3; ++i) r->forward(torch::randn({2, 6, 16, 16}) * 2 + 1);
      for (auto& p : r->named_parameters())
        if (p.key().find("_bn") != std::string::npos) p.value().uniform_(0.5, 1.5);
    }
    r->eval();
    torch::NoGradGuard ng;
    const torch::Tensor x = torch::randn({1, 6, 15, 17});
    const RendererOutput before = r->forward(x);
    r->fold_batchnorm();
    const RendererOutput after = r->forward(x);
    EXPECT_LT((before.rgb - after.rgb).abs().max().item<float>(), 1e-4) << block;
    EXPECT_LT((before.mask - after.mask).abs().max().item<float>(), 1e-4) << block;
    // The BatchNorms were made identities as well: running them again changes nothing.
    NeuralRenderer copy(tiny(block));
    copy->eval();
    for (auto& p : copy->named_parameters()) p.value().copy_(r->named_parameters()[p.key()]);
    for (auto& b : copy->named_buffers()) b.value().copy_(r->named_buffers()[b.key()]);
    EXPECT_LT((copy->forward(x).rgb - after.rgb).abs().max().item<float>(), 1e-4) << block;
  }
  NeuralRenderer training(tiny("conv_bn_relu"));
  EXPECT_THROW(training->fold_batchnorm(), Error);  // train mode
}

TEST(Renderer, ShippedConfigsLoad) {
  const RendererConfig fast = load_renderer_config(default_renderer_config_path());
  EXPECT_EQ(fast.in_channels, 18);
  EXPECT_EQ(fast.mask_channels, 2);
  const RendererConfig paper = load_renderer_config(paper_renderer_config_path());
  EXPECT_EQ(paper.in_channels, 17);
  EXPECT_EQ(paper.mask_channels, 1);
  EXPECT_EQ(paper.filters, (std::vector<int>{16, 32, 64, 128, 256}));
  EXPECT_EQ(paper.json.at("version"), 1);
}

}  // namespace
}  // namespace pd
