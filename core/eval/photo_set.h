// `pointdrape bench photo-set`: the single-image fit (run_fit: body, then outfit code) over a set
// of real photos, each with its keypoints and, where it has them, cloth and person masks (the set
// assets/devset/make_devset.py builds; docs/FORMATS.md "Photo set"). Per photo: the visible-point
// mask IoU, the fraction of the outfit's splatted pixels outside the cloth mask, the body's
// keypoint error on the fit's working crop (crop_size px, 512 by default) and in image pixels, the
// starting orientation kept, seconds; then the means and the worst photo. A photo whose fit fails
// is reported with its error and the run goes on.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

namespace pd {

class JobContext;

struct PhotoSetOptions {
  std::string set_dir;        // folder with photo_set.json
  std::string only;           // "" = every photo; else the names (comma-separated) to run
  bool person_masks = true;   // use a photo's person mask (the body fit's silhouette term) when it has one
  std::string body_config, outfit_config;  // "" = the shipped configs
  std::string overlays;       // "" = none; else a folder for each photo's overlay PNG (fitted body + points)
};

nlohmann::json bench_photo_set(const PhotoSetOptions& options, JobContext* ctx = nullptr);

}  // namespace pd
