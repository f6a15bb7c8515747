// Draping-model files: config + network weights + the GLO outfit codes it was
// trained with + the fingerprint of the body model it was trained for.
// Format (docs/FORMATS.md): a libtorch archive with tensors "config" (uint8
// JSON text), "meta" (uint8 JSON: body fingerprint, outfits, training summary),
// "codes" (K,d) float32, and the network's parameters by name.
#pragma once
#include <string>
#include <vector>

#include "core/drape/network.h"

namespace pd {

struct DrapeModel {
  DrapeConfig config;
  DrapeNet net{nullptr};
  torch::Tensor codes;                      // (K,d) training outfit codes
  std::vector<std::string> outfit_ids;      // K
  std::vector<std::string> outfit_classes;  // K
  std::string body_fingerprint;             // body_fingerprint() of the body it was trained for
  std::string body_name;                    // file name, for messages
  std::string training_json = "{}";         // command, seed, data size, time, curves
};

// Content fingerprint of a body model file (FNV-1a 64 of its bytes, hex).
std::string body_fingerprint(const std::string& body_path);
// pd::Error naming `path` unless `fingerprint` (stored in that file, with `body_name`) is
// body_path's: "this <what> for another body model ('<name>', fingerprint ...) than
// <body_path> (fingerprint ...); <remedy>". `what` e.g. "draping model was trained".
void check_body_fingerprint(const std::string& path, const std::string& what, const std::string& fingerprint,
                            const std::string& body_name, const std::string& body_path, const std::string& remedy);

// A fresh model for `config` with K codes ~ N(0, init_std^2), seeded.
DrapeModel make_drape_model(const DrapeConfig& config, int num_codes, double init_std, uint64_t seed);

void save_drape_model(const DrapeModel& model, const std::string& path);  // atomic
// Loads a model; when `body_path` is not empty the model must have been trained
// for that body (same fingerprint), else pd::Error naming both.
DrapeModel load_drape_model(const std::string& path, const std::string& body_path = "");

// The shipped model (assets/models/drape_default.pt).
std::string default_drape_model_path();

}  // namespace pd
