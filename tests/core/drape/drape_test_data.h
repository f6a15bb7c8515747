// A tiny draping network and data set shared by the drape and eval tests.
#pragma once
#include <torch/torch.h>

#include <string>
#include <vector>

#include "core/drape/drape_data.h"
#include "core/drape/model_file.h"
#include "core/drape/train.h"

namespace {

pd::DrapeConfig tiny_config() {
  return pd::parse_drape_config(R"({
    "name": "tiny", "code_dim": 8, "style_mlp": [32, 32], "width": 32, "output_hidden": 32,
    "block_types": {"A": [{"dim": 2, "grid": 16, "features": 8}, {"dim": 3, "grid": 8, "features": 8}]},
    "blocks": ["A", "A"]})",
                                "tiny config");
}

// K outfits x P poses. Targets are a deterministic function of the body points,
// different per outfit (a looser or a longer garment), so a perfect fit is 0.
pd::DrapeData tiny_data(int K, int P, int N, uint64_t seed) {
  torch::manual_seed(seed);
  pd::DrapeData d;
  std::vector<torch::Tensor> bodies, targets;
  std::vector<int64_t> outfit;
  torch::Tensor base = (torch::rand({N, 3}) - 0.5) * torch::tensor({0.5f, 1.6f, 0.3f});
  for (int k = 0; k < K; ++k) {
    d.outfit_ids.push_back("o" + std::to_string(k));
    d.outfit_classes.push_back(k % 2 ? "skirt" : "tshirt");
    for (int p = 0; p < P; ++p) {
      torch::Tensor body = base + 0.02 * p * torch::sin(base * 3) + torch::tensor({0.1f * p, 0.9f, 0.0f});
      torch::Tensor off = k % 2 ? torch::tensor({0.0f, -0.06f, 0.0f}) : torch::tensor({0.0f, 0.0f, 0.0f});
      torch::Tensor radial = body * torch::tensor({1.0f, 0.0f, 1.0f}) * (0.1f + 0.1f * (k / 2));
      bodies.push_back(body);
      targets.push_back(body + radial + off);
      outfit.push_back(k);
    }
  }
  d.body_points = torch::stack(bodies);
  d.targets = torch::stack(targets);
  d.global_orient = torch::zeros({K * P, 3});
  d.outfit = torch::tensor(outfit, torch::kInt64);
  return d;
}

// Training options under which the tiny model learns the tiny data within tens of epochs (lr 3e-3,
// the codes 3e-2).
inline pd::DrapeTrainOptions tiny_train_options(int epochs, int batch, int points) {
  pd::DrapeTrainOptions opt;
  opt.epochs = epochs;
  opt.batch = batch;
  opt.points = points;
  opt.lr = 3e-3;
  opt.lr_codes = 3e-2;
  return opt;
}

}  // namespace
