// `pointdrape bench fit-stress`: the body fit under damaged keypoints, for the pose prior's sake
// (issue 20, item 2). On the bundled sample (assets/samples: photo, mask, BODY_25 keypoints and
// the true body in sample_truth.json) the body is fitted once from the clean keypoints, then
// `trials` times from keypoints with `drop` of the detected ones removed at random and every
// confidence multiplied by U(1 - conf_noise, 1) (plus Gaussian pixel noise), once with each pose
// prior: the synthetic presets and the mocap file. Joint error: mean over the 24 joints of the
// root-relative 3D distance (body frame, mm) to the clean fit and to the truth; keypoint error:
// the fitted body's projection at the DROPPED keypoints against their clean positions (px of the
// photo) - what a prior must fill in.
#pragma once
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace pd {

struct FitStressOptions {
  int trials = 10;
  double drop = 0.2;         // fraction of the detected keypoints removed per trial
  double conf_noise = 0.5;   // confidence *= U(1 - conf_noise, 1)
  double px_noise = 2.0;     // Gaussian position noise, px of the photo
  uint64_t seed = 0;
  std::string sample_dir;    // "" = assets/samples
  std::string mocap;         // mocap pose file ("" = the config's pose_prior_mocap)
  int mix = -1;              // synthetic poses mixed into the mocap prior (-1 = the config's)
};

nlohmann::json bench_fit_stress(const FitStressOptions& options);

}  // namespace pd
