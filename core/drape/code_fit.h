// 3D code fitting: one outfit code fitted to samples of a DrapeData with the draping
// network frozen (Chamfer in 3D), starting from the best of the model's training codes.
// Used by the trainer's validation, the warm start and the held-out evaluation.
#pragma once
#include <vector>

#include "core/drape/drape_data.h"
#include "core/drape/model_file.h"

namespace pd {

struct CodeFitOptions {
  int steps = 100;
  int starts = 4;        // best training codes tried as starting points
  int points = 2048;     // points sampled per step
  double lr = 0.05;
  uint64_t seed = 0;
};

// The `count` codes of `cand` (K,d) whose drapes fit sample `row` best (Chamfer on up to 1024
// sampled points), best first. Grad mode off.
torch::Tensor best_fitting_codes(DrapeNet& net, const DrapeData& data, int64_t row, const torch::Tensor& cand,
                                 int64_t count, int points);

// Fits one code (d) to samples `rows` of `data` (same outfit), network frozen,
// with the Chamfer loss in 3D. Starts from the best of the model's training codes.
torch::Tensor fit_code_3d(DrapeModel& model, const DrapeData& data, const std::vector<int64_t>& rows,
                          const CodeFitOptions& opt);

}  // namespace pd
