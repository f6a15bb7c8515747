// `pointdrape eval-geometry`: the paper's single-image geometry protocol on a held-out
// garment set (DESIGN.md, "Evaluation protocol"). For each outfit: render ONE image of
// its first sample (cloth mask with body occlusion + projected body keypoints), fit the
// body and the outfit code from that image alone, drape the code on the ground-truth
// bodies of the other samples (unseen poses) and measure the squared Chamfer distance to
// the simulated points. Baseline: the outfit as offsets along the body normals
// (SMPL+D-style), fitted to the same mask with the same 2D Chamfer and visibility, then
// carried to the other poses by the body.
// Chamfer convention: mean_i min_j |a_i-b_j|^2 + mean_j min_i |a_i-b_j|^2 (m^2, the two
// directions SUMMED), averaged over samples - as eval-drape.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

#include "core/util/job.h"

namespace pd {

struct EvalGeometryOptions {
  std::string data;            // held-out dataset folder
  std::string model;           // draping model ("" = default)
  std::string outfit_config;   // "" = assets/configs/fit_outfit.json
  int max_outfits = 0;         // 0 = all
  int max_poses = 0;           // validation poses per outfit (0 = all but the first)
  int image_size = 512;        // rendered image (body fit); the outfit fit uses its own size
  bool fit_body = true;        // false: use the true body of the fitting image
  int baseline_iterations = 150;
  double baseline_smoothness = 20.0;
  int thickness_neighbours = 16;  // k of the cloud thickness (cloud_surface.h)
  int sharpen_neighbours = 24;    // k of the sharpened prediction's local surfaces (project_to_local_surfaces)
  double sharpen_strength = 1.0;  // its step: 1 = onto the local surface
};

nlohmann::json eval_geometry(const EvalGeometryOptions& options, JobContext* ctx = nullptr);

}  // namespace pd
