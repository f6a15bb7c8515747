// `pointdrape eval-drape`: the draping network on held-out outfits - a code fitted in 3D
// on each outfit's first poses (core/drape/code_fit.h), the Chamfer and EMD on the others.
#pragma once
#include <string>

#include "core/drape/code_fit.h"
#include "core/drape/losses.h"

namespace pd {

class JobContext;

struct DrapeEvalOptions {
  int fit_poses = 2;     // first poses of each outfit used to fit its code
  CodeFitOptions fit;
  bool emd = true;
  AuctionOptions emd_eval{0.002f, 300};
  int emd_points = 2048; // EMD on this many points sampled from each cloud (the auction is O(N^2) per round)
  int max_outfits = 0;   // 0 = all
  int thickness_neighbours = 16;  // k of the cloud thickness (core/geom/cloud_surface.h); 0 = not measured
};
// Held-out evaluation (see `pointdrape eval-drape`): JSON with chamfer_m2 (mean
// over samples of mean squared NN distance each way, summed over both
// directions, m^2) on the poses after the fitting poses, per_class chamfer, emd_m, samples,
// outfits, and fit_chamfer_m2 / per_class_fit_chamfer_m2: the same metric on the fitting poses
// themselves (what the network can drape at all; the gap to chamfer_m2 is the new poses' share).
std::string eval_drape(DrapeModel& model, const DrapeData& holdout, const DrapeEvalOptions& opt,
                       JobContext* ctx = nullptr);
// pd::Error naming `model_path` and the metric when eval_drape's result holds a NaN/inf metric
// (written as null): a network whose output is not finite (eval-drape refuses such a result).
void check_eval_drape_finite(const std::string& result_json, const std::string& model_path);

}  // namespace pd
