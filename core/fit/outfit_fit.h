// Outfit-code fitting from one image (FACTS, "Outfit code fitting"): the draping
// network is frozen; T random codes are optimised in parallel against the cloth
// mask with a 2D Chamfer loss between the VISIBLE projected points and the mask
// pixels (coordinates divided by image_size/10), visibility from the body depth map
// (hard mask, no gradient). After the coarse phase the codes are unit-normalised,
// averaged by sequential pairwise slerp(0.5), rescaled to their mean norm, and refined.
// The best code seen (checked every `eval_every` iterations) is returned.
// Adam lr 0.1, betas (0.5, 0.9), eps 1e-4, lr *= 0.992 per iteration.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include <torch/types.h>

#include "core/geom/camera.h"
#include "core/fit/visibility.h"
#include "core/io/mask.h"
#include "core/util/job.h"

namespace pd {

struct OutfitFitOptions {
  int starts = 4;                 // T
  int coarse_iterations = 100;
  int refine_iterations = 100;
  double lr = 0.1, beta1 = 0.5, beta2 = 0.9, eps = 1e-4, lr_decay = 0.992;
  int eval_every = 20;            // best-code check period
  double visibility_tolerance = 2.5e-3;  // metres of camera depth
  int image_size = 256;           // working resolution of the outfit fit (crop side)
  double splat_radius_px = 1.5;   // per 256 px of image size, for the IoU splat
  double init_std = 1.0;          // random normal codes (projected into the unit ball by the network)
  uint64_t seed = 0;
  // Start selection: with start_pool > starts, that many candidate codes are scored by the
  // loss (one frozen forward each, no gradient) and the `starts` best begin the coarse phase.
  // Candidates are drawn from start_candidates (e.g. the model's training codes, the GLO
  // prior) when set, otherwise from the random normal. start_pool 0 = FACTS' plain random starts.
  int start_pool = 0;
  // Weight of the point -> mask direction of the Chamfer loss (1 = FACTS' plain sum): above 1,
  // visible points outside the cloth mask cost more than mask pixels left uncovered.
  double outside_weight = 1.0;
  torch::Tensor start_candidates;  // (K,d), not from the JSON
};
OutfitFitOptions load_outfit_fit_options(const std::string& path = "");  // assets/configs/fit_outfit.json

// Frozen draping function: codes (T,d) -> clouds (T,N,3) in the world frame of the
// fitted body (the image's pose), differentiable in the codes.
using DrapeFunction = std::function<torch::Tensor(const torch::Tensor& codes)>;

struct OutfitFitState {          // published every iteration
  std::vector<float> points;     // N*3 world, current best hypothesis
  std::vector<uint8_t> visible;  // N
  std::vector<float> code;
  int iteration = 0, total = 0;
  double loss = 0;
  bool refining = false;
};

struct OutfitFitResult {
  std::vector<float> code;       // d
  std::vector<float> points;     // N*3 world, draped with `code`
  std::vector<uint8_t> visible;  // N
  double loss = 0;               // Chamfer (scaled coordinates, both directions summed)
  double mask_iou = 0;           // splatted visible points vs the mask
  double outside_mask = 0;       // fraction of the splatted visible points' pixels outside the mask
  int iterations = 0;
  double seconds = 0;
  std::vector<double> loss_curve;  // per iteration (coarse: best of the T codes)
};

// `camera` and `mask` share the image (camera.width == mask.width ...);
// `body_depth` is the body rasterised through `camera` (rasterize_depth).
OutfitFitResult fit_outfit_code(const DrapeFunction& drape, int code_dim, const Camera& camera, const Mask& mask,
                                const DepthMap& body_depth, const OutfitFitOptions& options, JobContext* ctx = nullptr,
                                Snapshot<OutfitFitState>* snapshot = nullptr);

// One view of a multi-view outfit fit (the frames of a capture): the frozen draping function
// of that frame's body, its camera, cloth mask and body depth map (all at the camera's size).
struct OutfitView {
  DrapeFunction drape;
  Camera camera;
  Mask mask;
  DepthMap depth;
};

// One code for several views, fitted jointly: fit_outfit_code on each of the first
// `seed_views` views gives candidate codes; the candidate with the lowest mean Chamfer over
// all views starts `joint_iterations` of Adam (options' lr, betas, decay) on that mean, and
// the best code seen is returned (points/visible of view 0, mask_iou the mean over views).
OutfitFitResult fit_outfit_code_views(const std::vector<OutfitView>& views, int code_dim,
                                      const OutfitFitOptions& options, int seed_views = 2,
                                      int joint_iterations = 100, JobContext* ctx = nullptr);

// The 2D Chamfer loss of one cloud (differentiable in uv): uv (N,2) pixels, visible (N) bool.
// Returns w * mean_i |p_i - nearest mask px|^2 + mean_m |m - nearest visible p|^2 in
// coordinates divided by image_size/10 (w = outside_weight, 1 by default). Internally uses
// distance transforms (nearest pixel to the rounded position; exact distance to it).
class MaskChamfer {
 public:
  explicit MaskChamfer(const Mask& mask, double outside_weight = 1.0);
  torch::Tensor operator()(const torch::Tensor& uv, const std::vector<uint8_t>& visible) const;

 private:
  int w_, h_;
  std::vector<int32_t> nearest_;  // per pixel: index of the nearest mask pixel (y*w+x)
  torch::Tensor mask_xy_;         // (M,2) float pixel coordinates of the mask pixels
  std::vector<int32_t> mask_lin_;
  float scale_;
  double outside_weight_;
};

// Splat visible points (discs of `radius_px`) into a mask of the camera's size.
Mask splat_points_mask(const std::vector<float>& points, const std::vector<uint8_t>& visible, const Camera& camera,
                       double radius_px);

// Sequential pairwise slerp(0.5) of unit-normalised codes, rescaled to their mean norm.
torch::Tensor average_codes_slerp(const torch::Tensor& codes);  // (T,d) -> (d)

}  // namespace pd
