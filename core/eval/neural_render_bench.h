// bench neural-render: the appearance renderer's speed on this machine. One JSON object:
// per size (256, 512) the median ms of the shipped renderer (assets/configs/
// renderer_fast.json, BatchNorm folded, channels-last) and of the paper's renderer
// (renderer_paper.json, filters 16..256, 17 input channels) measured alternately in the
// same run, their ratio, the point rasteriser's ms (8192 points over a body layer) and
// its share of a full shipped frame (raster + renderer).
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pd {

struct NeuralRenderBenchOptions {
  int repeats = 30;   // timed frames per renderer and size (after warm-up)
  int warmup = 5;
  std::string shipped_config;  // "" = default
  std::string paper_config;    // "" = default
  std::vector<int> sizes{256, 512};  // square frame sizes in pixels (JSON keys)
};

nlohmann::json bench_neural_render(const NeuralRenderBenchOptions& options);

}  // namespace pd
