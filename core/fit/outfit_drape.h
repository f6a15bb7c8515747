// The draping network as the outfit fit and retargeting see it (torch side):
// a frozen network, a body, and the body's pose -> a differentiable function of
// the outfit codes (core/fit/outfit_fit.h DrapeFunction), and one-shot draping.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "core/body/body.h"
#include "core/fit/outfit_fit.h"

namespace pd {

class DrapeNet;

struct OutfitModel {
  std::shared_ptr<DrapeNet> net;
  int code_dim = 8;
  std::string source;   // file it came from, or "untrained:<config>"
  torch::Tensor codes;  // (K,d) the training outfits' codes (undefined for an untrained network)
};

// `path`: a trained model file, or a drape config JSON (an UNTRAINED network with
// seed 0, for tests and for running the pipeline before weights exist), or "" for
// the shipped default (assets/models/), falling back to the untrained
// assets/configs/drape_fast.json with a warning when no weights are shipped.
// `body_path` not empty: a trained model must have been trained for that body (the check
// eval-drape makes; pd::Error naming the model and both bodies otherwise).
OutfitModel load_outfit_model(const std::string& path = "", const std::string& body_path = "");

// Codes (T,d) -> (T,8192,3) world points for `params` on `body` (frozen network). An output with
// NaN/inf (corrupt weights) is a pd::Error naming the model; `params` are checked first
// (body_params_check.h).
DrapeFunction make_drape_function(const OutfitModel& model, const Body& body, const BodyParams& params);
// One drape (no grad): N*3 world points.
std::vector<float> drape_outfit(const OutfitModel& model, const Body& body, const BodyParams& params,
                                const std::vector<float>& code);

}  // namespace pd
