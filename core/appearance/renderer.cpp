// The U-Net renderer of the appearance (see renderer.h).
//
// Level i (0 = full resolution) has filters[i] channels. Encoder: level 0 convolves the
// input, level i > 0 convolves the 2x2 average pool of level i-1. Decoder: from the coarsest
// level up, bilinear upsampling to the skip's size, concatenation [up, skip], a block of
// filters[i]. Heads: one 1x1 convolution of filters[0] -> 3 + mask_channels, split into
// RGB (tanh) and mask (sigmoid). A block is convs_per_level[i] (default convs_per_block)
// units of one of:
//   conv_bn_relu: Conv3x3 -> BatchNorm -> ReLU
//   gated:        Conv3x3 (2c) -> BatchNorm -> ReLU(f) * sigmoid(g)
//   separable:    depthwise Conv3x3 -> Conv1x1 -> BatchNorm -> ReLU
// Every convolution has a bias, so fold_batchnorm() can absorb the BatchNorm into the
// convolution before it.
#include "core/appearance/renderer.h"

#include <cmath>

#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace pd {

namespace {

namespace nn = torch::nn;

const char* const kBlockTypes = "conv_bn_relu, gated or separable";

bool known_block(const std::string& b) { return b == "conv_bn_relu" || b == "gated" || b == "separable"; }

// One unit of a block: [depthwise] conv -> BN -> activation.
struct Unit {
  nn::Conv2d depthwise{nullptr};  // separable only
  nn::Conv2d conv{nullptr};
  nn::BatchNorm2d bn{nullptr};
  bool gated = false;
};

}  // namespace

RendererConfig renderer_config_from_json(const nlohmann::json& j, const std::string& where) {
  check_config_version(j, where);
  RendererConfig c;
  read_opt(j, "in_channels", c.in_channels, where);
  read_opt(j, "filters", c.filters, where);
  read_opt(j, "block", c.block, where);
  read_opt(j, "convs_per_block", c.convs_per_block, where);
  read_opt(j, "convs_per_level", c.convs_per_level, where);
  read_opt(j, "mask_channels", c.mask_channels, where);
  if (c.in_channels < 1) throw_error(where + ": key 'in_channels'", ">= 1, got " + std::to_string(c.in_channels));
  if (c.filters.empty()) throw_error(where + ": key 'filters'", "at least one level");
  for (int f : c.filters)
    if (f < 1) throw_error(where + ": key 'filters'", "positive channel counts, got " + std::to_string(f));
  if (c.filters.size() > 8) throw_error(where + ": key 'filters'", "at most 8 levels");
  if (!known_block(c.block)) throw_error(where + ": key 'block'", std::string(kBlockTypes) + ", got '" + c.block + "'");
  if (c.convs_per_block < 1) throw_error(where + ": key 'convs_per_block'", ">= 1");
  if (!c.convs_per_level.empty()) {
    if (c.convs_per_level.size() != c.filters.size())
      throw_error(where + ": key 'convs_per_level'", "one count per level (" + std::to_string(c.filters.size()) + ")");
    for (int n : c.convs_per_level)
      if (n < 1) throw_error(where + ": key 'convs_per_level'", "counts >= 1");
  }
  if (c.mask_channels < 0 || c.mask_channels > 2)
    throw_error(where + ": key 'mask_channels'", "0, 1 (person) or 2 (person, cloth)");
  c.json = j;
  return c;
}

RendererConfig load_renderer_config(const std::string& path) {
  return renderer_config_from_json(parse_json(read_file(path), path), path);
}

std::string default_renderer_config_path() { return asset_path("configs/renderer_fast.json"); }
std::string paper_renderer_config_path() { return asset_path("configs/renderer_paper.json"); }

struct NeuralRendererImpl::Layers {
  std::vector<std::vector<Unit>> encoder, decoder;  // decoder[i]: level i (i < levels-1)
  nn::Conv2d head{nullptr};
  bool folded = false;
};

NeuralRendererImpl::NeuralRendererImpl(const RendererConfig& config) : config_(config), layers_(std::make_shared<Layers>()) {
  // Validates a hand-made config the same way as a file's; one without its JSON gets it.
  const nlohmann::json as_json = {{"version", kConfigVersion}, {"in_channels", config.in_channels},
                                  {"filters", config.filters}, {"block", config.block},
                                  {"convs_per_block", config.convs_per_block},
                                  {"convs_per_level", config.convs_per_level},
                                  {"mask_channels", config.mask_channels}};
  renderer_config_from_json(as_json, "renderer config");
  if (config_.json.is_null()) config_.json = as_json;
  const int L = int(config.filters.size());
  auto convs_at = [&](int level) {
    return config.convs_per_level.empty() ? config.convs_per_block : config.convs_per_level[size_t(level)];
  };
  auto make_block = [&](const std::string& name, int in, int out, int n) {
    std::vector<Unit> block;
    for (int u = 0; u < n; ++u) {
      Unit unit;
      const std::string tag = name + "_" + std::to_string(u);
      const int cin = u == 0 ? in : out;
      if (config.block == "separable") {
        unit.depthwise = register_module(tag + "_dw", nn::Conv2d(nn::Conv2dOptions(cin, cin, 3).padding(1).groups(cin)));
        unit.conv = register_module(tag + "_conv", nn::Conv2d(nn::Conv2dOptions(cin, out, 1)));
        unit.bn = register_module(tag + "_bn", nn::BatchNorm2d(out));
      } else {
        unit.gated = config.block == "gated";
        const int c = unit.gated ? 2 * out : out;
        unit.conv = register_module(tag + "_conv", nn::Conv2d(nn::Conv2dOptions(cin, c, 3).padding(1)));
        unit.bn = register_module(tag + "_bn", nn::BatchNorm2d(c));
      }
      block.push_back(unit);
    }
    return block;
  };
  for (int i = 0; i < L; ++i)
    layers_->encoder.push_back(
        make_block("down" + std::to_string(i), i == 0 ? config.in_channels : config.filters[size_t(i - 1)],
                   config.filters[size_t(i)], convs_at(i)));
  for (int i = 0; i + 1 < L; ++i)
    layers_->decoder.push_back(make_block("up" + std::to_string(i),
                                          config.filters[size_t(i + 1)] + config.filters[size_t(i)],
                                          config.filters[size_t(i)], convs_at(i)));
  layers_->head = register_module("head", nn::Conv2d(nn::Conv2dOptions(config.filters[0], 3 + config.mask_channels, 1)));
  // Channels-last convolution weights (the layout of the activations).
  torch::NoGradGuard no_grad;
  for (auto& p : parameters())
    if (p.dim() == 4) p.set_data(p.contiguous(torch::MemoryFormat::ChannelsLast));
}

namespace {

torch::Tensor run_block(std::vector<Unit>& block, torch::Tensor x, bool folded) {
  for (Unit& u : block) {
    if (u.depthwise) x = u.depthwise->forward(x);
    x = u.conv->forward(x);
    if (!folded) x = u.bn->forward(x);
    if (u.gated) {
      const auto parts = x.chunk(2, 1);
      x = torch::relu(parts[0]) * torch::sigmoid(parts[1]);
    } else {
      x = torch::relu(x);
    }
  }
  return x;
}

}  // namespace

RendererOutput NeuralRendererImpl::forward(const torch::Tensor& input) {
  if (!input.defined() || input.dim() != 4 || input.size(1) != config_.in_channels)
    throw_error("renderer input", "(B," + std::to_string(config_.in_channels) + ",H,W), got " +
                                      (input.defined() ? c10::str(input.sizes()) : std::string("none")));
  const int L = int(config_.filters.size());
  const int64_t H = input.size(2), W = input.size(3), m = int64_t(1) << (L - 1);
  const int64_t ph = (m - H % m) % m, pw = (m - W % m) % m;
  torch::Tensor x = input.to(torch::kFloat32);
  if (ph || pw) x = torch::constant_pad_nd(x, {0, pw, 0, ph}, 0.0);
  x = x.contiguous(torch::MemoryFormat::ChannelsLast);
  std::vector<torch::Tensor> skips;
  for (int i = 0; i < L; ++i) {
    if (i > 0) x = torch::avg_pool2d(x, 2);
    x = run_block(layers_->encoder[size_t(i)], x, layers_->folded);
    skips.push_back(x);
  }
  for (int i = L - 2; i >= 0; --i) {
    const torch::Tensor& skip = skips[size_t(i)];
    x = torch::upsample_bilinear2d(x, {skip.size(2), skip.size(3)}, /*align_corners=*/false);
    x = run_block(layers_->decoder[size_t(i)], torch::cat({x, skip}, 1), layers_->folded);
  }
  x = layers_->head->forward(x);
  if (ph || pw) x = x.slice(2, 0, H).slice(3, 0, W);
  RendererOutput out;
  out.rgb = torch::tanh(x.slice(1, 0, 3));
  out.mask = torch::sigmoid(x.slice(1, 3, 3 + config_.mask_channels));
  return out;
}

void NeuralRendererImpl::fold_batchnorm() {
  if (layers_->folded) return;
  if (is_training()) throw_error("fold_batchnorm", "a renderer in eval mode (folding is for inference only)");
  torch::NoGradGuard no_grad;
  auto fold = [](Unit& u) {
    auto& bn = u.bn;
    const torch::Tensor scale = bn->weight / torch::sqrt(bn->running_var + bn->options.eps());
    u.conv->weight.mul_(scale.view({-1, 1, 1, 1}));
    u.conv->bias.sub_(bn->running_mean).mul_(scale).add_(bn->bias);
    // The BatchNorm becomes the identity too, so a folded renderer saved and loaded again
    // (without the flag) computes the same.
    bn->weight.fill_(1);
    bn->bias.zero_();
    bn->running_mean.zero_();
    bn->running_var.fill_(1 - bn->options.eps());
  };
  for (auto& block : layers_->encoder)
    for (Unit& u : block) fold(u);
  for (auto& block : layers_->decoder)
    for (Unit& u : block) fold(u);
  layers_->folded = true;
}

}  // namespace pd
