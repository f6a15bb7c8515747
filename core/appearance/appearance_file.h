// Appearance files (.pt): everything a captured look needs to be rendered on a new
// pose and shape. A libtorch archive (docs/FORMATS.md "Appearance file") with tensors
// "meta" (uint8 JSON: version, kind "pointdrape-appearance", body fingerprint and
// name, drape model fingerprint, raster settings, renderer config, capture summary,
// training summary), "point_descriptors" (N,p), "body_descriptors" (V,p), "code" (d),
// "betas" (10) and the renderer's parameters and buffers under "renderer.<name>".
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "core/appearance/point_raster.h"
#include "core/appearance/renderer.h"

namespace pd {

struct Appearance {
  RendererConfig renderer_config;
  NeuralRenderer renderer{nullptr};
  torch::Tensor point_descriptors;  // (N,p); undefined for the body-only baseline
  torch::Tensor body_descriptors;   // (V,p)
  std::vector<float> code;          // outfit code (d)
  std::vector<float> betas;         // the captured body's shape (10)
  PointRasterSettings raster;
  std::string body_fingerprint, body_name;  // the body model it was captured for
  std::string drape_fingerprint;            // the draping model its points come from
  nlohmann::json capture = nlohmann::json::object();   // source folder name, frames, size
  nlohmann::json training = nlohmann::json::object();  // command, seed, time, loss/SSIM curve
};

void save_appearance(const Appearance& a, const std::string& path);  // atomic
// pd::Error naming the file: unreadable, not an appearance file, another version,
// tensors of the wrong shape; with `body_path`, a file made for another body model.
Appearance load_appearance(const std::string& path, const std::string& body_path = "");

// A renderer-only file (the shipped prior, assets/models/renderer_prior.pt): same
// archive with meta kind "pointdrape-renderer" and no descriptors.
void save_renderer(const NeuralRenderer& r, const RendererConfig& c, const nlohmann::json& training, const std::string& path);
NeuralRenderer load_renderer(const std::string& path, RendererConfig* config = nullptr);
std::string default_renderer_prior_path();  // assets/models/renderer_prior.pt

}  // namespace pd
