// The neural renderer of the appearance: a U-Net (FACTS "Appearance") configured from
// JSON (assets/configs/renderer_*.json): per level a block of `convs_per_block`
// Conv-BN-ReLU (or gated convolutions), `filters` per level, average-pool down,
// bilinear up, skip connections; an RGB head (tanh, [-1,1]) and a mask head (sigmoid,
// `mask_channels`: 0 = person, 1 = cloth; "block" may also be "separable": depthwise 3x3 +
// pointwise 1x1 + BN + ReLU). Inputs of any size (padded internally to a
// multiple of 2^(levels-1) and cropped back). Channels-last memory throughout.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

namespace pd {

struct RendererConfig {
  int in_channels = 18;                    // p descriptors + point coverage + body coverage
  std::vector<int> filters{16, 32, 64, 128, 256};
  std::string block = "conv_bn_relu";      // or "gated"
  int convs_per_block = 2;
  std::vector<int> convs_per_level;        // optional per-level counts (empty: convs_per_block everywhere)
  int mask_channels = 2;
  nlohmann::json json;                     // the file as read (saved with appearance files)
};

// Reads a config file (version checked, pd::Error naming the file and field).
RendererConfig load_renderer_config(const std::string& path);
RendererConfig renderer_config_from_json(const nlohmann::json& j, const std::string& where);
// The shipped renderer config (assets/configs/renderer_fast.json) and the paper's
// (renderer_paper.json: filters 16..256, 17 input channels, mask_channels 1).
std::string default_renderer_config_path();
std::string paper_renderer_config_path();

struct RendererOutput {
  torch::Tensor rgb;   // (B,3,H,W) in [-1,1]
  torch::Tensor mask;  // (B,M,H,W) in (0,1)
};

class NeuralRendererImpl : public torch::nn::Module {
 public:
  explicit NeuralRendererImpl(const RendererConfig& config);
  // x: (B,C,H,W) float32 (any memory format; made channels-last). Checks C.
  RendererOutput forward(const torch::Tensor& x);
  // Inference speed-up: folds each BatchNorm into its convolution (eval mode only;
  // outputs unchanged within float rounding). Irreversible: do not train afterwards.
  void fold_batchnorm();
  const RendererConfig& config() const { return config_; }

 private:
  RendererConfig config_;
  struct Layers;
  std::shared_ptr<Layers> layers_;
};
TORCH_MODULE(NeuralRenderer);

}  // namespace pd
