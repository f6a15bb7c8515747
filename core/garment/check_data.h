// check-data: dataset statistics and quality checks, one JSON object.
// penetration_frac: garment vertices deeper than `depth` inside the posed body
// MESH (signed distance by angle-weighted pseudo-normals, searched within 5 cm).
// max_stretch: largest edge length / rest length - 1 over all samples.
// hem: skirt/dress hem loop mean height below the hip joints in standing samples.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

namespace pd {

struct CheckDataOptions {
  std::string body_path;   // overrides the dataset's body ("default" = shipped body)
  float depth = 0.002f;    // m
  int max_outfits = 0;     // 0 = all
};

// "pass" is true only when "failures" (one line each) is empty: the targets met, no NaN
// or infinite value (poses, betas, trans, vertices, points), rest meshes with faces and
// none degenerate, at least one outfit and one sample.
nlohmann::json check_garment_dataset(const std::string& dir, const CheckDataOptions& options = {});

}  // namespace pd
