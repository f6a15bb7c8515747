// `pointdrape bench drape`: forward time of the shipped draping network and of
// the paper-size network at 8192 points, measured in the same run.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

namespace pd {

struct DrapeBenchOptions {
  std::string model;         // shipped model (default asset) - its config and weights
  std::string paper_config;  // default assets/configs/drape_paper.json (random weights)
  int points = 8192;
  int repeats = 20;
  int paper_repeats = 5;
  bool backward = false;     // also time forward+backward (training step without the optimiser)
  int code_grad_batch = 0;   // > 0: also time the outfit fit's step: frozen weights, gradient of
                             // a loss on the output w.r.t. this many codes (shipped model only)
  int code_grad_repeats = 10;  // timed code-gradient steps
  std::string profile;       // write chrome://tracing profiles of one code-gradient step here and
                             // of one inference forward to <profile>.forward.json
};

// {"ms_forward_8192", "paper_ms_forward_8192", "ratio", "threads", ...} (medians).
nlohmann::json bench_drape(const DrapeBenchOptions& opt);

}  // namespace pd
