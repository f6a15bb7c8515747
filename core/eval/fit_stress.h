// `pointdrape bench fit-stress`: the body fit under damaged keypoints and turned views, for the
// pose prior's and the orientation choice's sake (issue 20, item 2).
//
// Damaged keypoints: on the bundled sample (assets/samples: photo, mask, BODY_25 keypoints and the
// true body in sample_truth.json) the body is fitted once from the clean keypoints, then `trials`
// times from keypoints with `drop` of the detected ones removed at random and every confidence
// multiplied by U(1 - conf_noise, 1) (plus Gaussian pixel noise), once per configuration: the
// synthetic pose prior, the mocap one, and the mocap one started from the front orientation only
// (`init_yaws_deg` [0]). Joint error: mean over the 24 joints of the root-relative 3D distance (mm,
// camera axes) to the clean fit and to the truth; keypoint error: the fitted body's projection at
// the DROPPED keypoints against their clean positions (px of the photo) - what a prior must fill in.
//
// Turned views: the true body seen by a camera orbiting it by each of `view_yaws_deg` (0 front,
// 90 its left side, 180 its back), its BODY_25 keypoints projected, those the body hides (more
// than 12 cm behind the body's surface at their pixel: the far arm of a side view, the face of a
// back view) left out; fitted from those keypoints alone (no mask), then `view_trials` times with
// them damaged as above. Per view: joint error against the truth (camera axes, root-relative), the
// facing error (angle between the fitted and the true body's forward direction, degrees), and the
// Chamfer (m^2, the eval's chamfer_m2) between one outfit draped on the fitted body and on the
// true one (root-relative, camera axes); damaged: the same against the view's clean fit.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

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
  std::vector<double> view_yaws_deg{0, 90, 180, 270};  // turned views (empty: none)
  int view_trials = 3;       // damaged keypoint sets per turned view
};

nlohmann::json bench_fit_stress(const FitStressOptions& options);

}  // namespace pd
