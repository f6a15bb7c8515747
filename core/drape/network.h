// Cloud-Transformer-style draping network G(z, body points) -> outfit points
// (paper Sec. 3.1; FACTS "Draping network"). Shapes: B batch, N points (any
// count; 8192 for the body model's fixed drape list), d = code_dim (8).
//
// Frames: the network works in the CANONICAL frame of the body: world points
// p are mapped to (p - t) R with R the body's global orientation (pose[0:3])
// and t the centroid of the body points; outputs are mapped back with
// q R^T + t. So the output is exactly equivariant to a translation of the body.
#pragma once
#include <string>
#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>
#include <torch/types.h>

namespace pd {

struct DrapeHeadSpec {
  int dim = 2;        // 2 (grid over the keys' xy) or 3
  int grid = 64;      // cells per axis
  int features = 16;  // channels splatted into the grid
};

struct DrapeConfig {
  std::string name;
  int code_dim = 8;
  std::vector<int> style_mlp{256, 512, 512, 512, 512};  // hidden widths of the code -> style MLP
  int width = 64;                                        // trunk channels
  std::vector<std::vector<DrapeHeadSpec>> blocks;        // heads of each block
  int output_hidden = 64;
  bool output_residual = true;  // output = body point + head (else the head is the absolute xyz)
  float key_scale = 1.0f;       // initial scale of the key transform (canonical metres -> tanh input)
  std::string json;             // the JSON text it was parsed from (stored in model files)
};

// Parses a config (assets/configs/drape_*.json, format in docs/FORMATS.md). `where`
// names the source in errors. Throws pd::Error on missing/invalid fields.
DrapeConfig parse_drape_config(const std::string& json_text, const std::string& where);
DrapeConfig load_drape_config(const std::string& path);

// Projects codes (B,d) into the unit L2 ball: z / max(1, |z|).
torch::Tensor project_to_unit_ball(const torch::Tensor& codes);

class DrapeNetImpl : public torch::nn::Module {
 public:
  explicit DrapeNetImpl(const DrapeConfig& config);

  // points (B,N,3) canonical-frame body points, codes (B,d) (projected into the
  // unit ball here) -> (B,N,3) canonical-frame outfit points. With grad mode off
  // it runs the fused inference kernels (same result, fewer passes over memory);
  // with every weight frozen and constant points (the outfit-code fit), a fused
  // forward with a hand-written backward to the codes.
  torch::Tensor forward(const torch::Tensor& points, const torch::Tensor& codes);

  const DrapeConfig& config() const { return config_; }

  // Growth (`train-drape --init` from a model with fewer blocks): copies src's weights into this
  // network, whose config must be src's with blocks appended (pd::Error naming `where` otherwise).
  // Each appended block's output AdaIN starts at scale `gain` (1 + gamma = gain, beta 0, both
  // independent of the code) and its other weights keep their fresh values, so the grown network
  // drapes like src up to O(gain) at first while every new weight still gets a gradient
  // (gain 0 reproduces src exactly, but then the new blocks cannot learn).
  void grow_from(const DrapeNetImpl& src, float gain, const std::string& where);
  int64_t num_parameters() const;
  // Tests: run the differentiable (autograd) path even with grad mode off, or
  // with frozen weights instead of the fused code-gradient path.
  void set_force_autograd_path(bool on) { force_autograd_path_ = on; }
  // True when no parameter requires a gradient (the outfit-code fit freezes them).
  bool weights_frozen() const;
  // Fused path for gradients w.r.t. the codes only (network_code_grad.cpp).
  struct CodeGrad;
  friend struct CodeGrad;

 private:
  // Biases that an instance norm follows are omitted (it cancels them).
  struct Head {
    DrapeHeadSpec spec;
    int kv_offset = 0;              // columns [kv_offset, +3) key offsets, [+3, +3+f) values in the block's kv
    torch::Tensor delta_b;          // (3) bias of the key offsets
    torch::Tensor offset_scale;     // (1) s, init 0: keys = p + s * delta
    torch::Tensor key_w, key_b;     // (3,3), (3): learned rotation/scale + shift before tanh
    torch::Tensor conv_w;           // (f,f,3,3[,3])
    int adain_values = 0, adain_out = 0;  // offsets into the AdaIN table
  };
  struct Block {
    std::vector<Head> heads;
    torch::Tensor kv_w;     // (sum(3+f), C): every head's key offsets and values in one product
    torch::Tensor union_w;  // (C, sum f)
    int adain_union = 0;
  };
  torch::Tensor head_forward(Head& h, const torch::Tensor& delta_raw, const torch::Tensor& values, const torch::Tensor& p,
                             const torch::Tensor& ab);
  torch::Tensor forward_infer(const torch::Tensor& p, const torch::Tensor& ab);  // fused, no autograd
  torch::Tensor forward_code_grad(const torch::Tensor& p, const torch::Tensor& ab);  // fused, d/d ab only
  int add_adain(int channels);

  DrapeConfig config_;
  bool force_autograd_path_ = false;
  std::vector<torch::Tensor> mlp_w_, mlp_b_;
  torch::Tensor adain_w_, adain_b_;  // style -> [gamma|beta] for every AdaIN layer
  std::vector<int> adain_channels_;
  int adain_total_ = 0;
  torch::Tensor stem_w_;
  int adain_stem_ = 0;
  std::vector<Block> blocks_;
  torch::Tensor out1_w_, out2_w_, out2_b_;
  int adain_out_ = 0;
};
TORCH_MODULE(DrapeNet);

// Canonical frame of a posed body: rotation R (B,3,3) from the global
// orientation (B,3) axis-angle and translation t (B,1,3) = centroid of body points.
struct CanonicalFrame {
  torch::Tensor R, t;
  torch::Tensor to_canonical(const torch::Tensor& world) const;  // (B,N,3) -> (B,N,3)
  torch::Tensor to_world(const torch::Tensor& canonical) const;
};
CanonicalFrame canonical_frame(const torch::Tensor& body_points, const torch::Tensor& global_orient);

// World-frame draping: body points (B,N,3), global orientation (B,3), codes (B,d) -> (B,N,3).
torch::Tensor drape_world(DrapeNet& net, const torch::Tensor& body_points, const torch::Tensor& global_orient,
                          const torch::Tensor& codes);

}  // namespace pd
