// The bundled sample (assets/samples/): a synthetic photo of a dressed body made by
// the project itself - the default body in a standing pose, an outfit from the garment
// templates skinned to the pose, a striped fabric texture, directional light, a
// gradient backdrop with a floor and sensor noise - with its cloth mask, OpenPose
// BODY_25 keypoints (projected body joints/landmarks + pixel noise) and the truth.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

namespace pd {

struct SampleOptions {
  int width = 600, height = 800;
  std::string outfit_class = "dress";  // a garment-template class
  uint64_t seed = 0;
  double focal = 3000.0;   // long lens: the fit assumes 5000 px, as in the paper's data
  double distance = 8.0;   // metres
  double keypoint_noise_px = 1.5;
  std::string body_path;   // "" = default body
};

// Writes <dir>/sample.png, sample_mask.png (0/255), sample_keypoints.json,
// sample_truth.json (body params, camera, outfit params). Returns the truth JSON.
nlohmann::json make_sample(const std::string& dir, const SampleOptions& options);

}  // namespace pd
