// The sampling floor and distances between garment datasets (see dataset_distance.h).
#include "core/eval/dataset_distance.h"

#include <torch/torch.h>

#include <cmath>
#include <map>
#include <set>

#include "core/drape/losses.h"
#include "core/garment/dataset_io.h"
#include "core/garment/garment_mesh.h"
#include "core/util/error.h"

namespace pd {

namespace {
// Mean (overall and per class) of `score(outfit, sample, k, p)` over samples p >= skip_poses
// of the first max_outfits outfits of `dataset_dir` (garment vertices read only when
// `with_vertices`); a negative score skips the sample.
template <class Score>
SamplingFloor mean_over_samples(const std::string& dataset_dir, int skip_poses, int max_outfits, bool with_vertices,
                                Score score) {
  const DatasetInfo info = read_dataset_info(dataset_dir);
  SamplingFloor out;
  std::map<std::string, std::pair<double, int64_t>> acc;
  double sum = 0;
  const int K = static_cast<int>(info.outfit_ids.size());
  torch::NoGradGuard ng;
  for (int k = 0; k < K && (max_outfits <= 0 || k < max_outfits); ++k) {
    const OutfitData o = read_outfit(dataset_dir, info.outfit_ids[k], true, with_vertices);
    for (int p = skip_poses; p < static_cast<int>(o.samples.size()); ++p) {
      const double c = score(o, o.samples[p], k, p);
      if (c < 0) continue;
      sum += c;
      auto& e = acc[o.garment_class];
      e.first += c;
      e.second += 1;
      ++out.samples;
    }
  }
  if (out.samples) out.chamfer_m2 = sum / out.samples;
  for (auto& [cls, v] : acc) out.per_class[cls] = v.first / v.second;
  return out;
}

double chamfer_of_clouds(const std::vector<float>& a, const std::vector<float>& b) {
  const int64_t na = static_cast<int64_t>(a.size() / 3), nb = static_cast<int64_t>(b.size() / 3);
  return chamfer_squared(torch::tensor(a).view({1, na, 3}), torch::tensor(b).view({1, nb, 3})).item<double>();
}
}  // namespace

SamplingFloor sampling_floor(const std::string& dataset_dir, int fit_poses, int max_outfits) {
  return mean_over_samples(dataset_dir, fit_poses, max_outfits, true,
                           [](const OutfitData& o, const PoseSampleData& s, int k, int p) -> double {
                             const int64_t n = static_cast<int64_t>(s.points.size() / 3);
                             if (n == 0 || o.rest.faces.empty()) return -1;
                             // Another seed than the generator's: an independent sample of the same surface.
                             const std::vector<float> fresh = sample_surface(
                                 s.vertices, o.rest.faces, static_cast<int>(n), 0x9e3779b9ull * (k + 1) + 7919ull * (p + 1));
                             return chamfer_of_clouds(s.points, fresh);
                           });
}

SamplingFloor dataset_distance(const std::string& dir_a, const std::string& dir_b, int skip_poses, int max_outfits,
                               bool same_sites) {
  const DatasetInfo info_b = read_dataset_info(dir_b);
  const std::set<std::string> ids_b(info_b.outfit_ids.begin(), info_b.outfit_ids.end());
  int64_t other_mesh = 0;
  OutfitData ob;  // b's copy of the outfit being compared, read once per outfit
  SamplingFloor out = mean_over_samples(dir_a, skip_poses, max_outfits, same_sites,
                           [&](const OutfitData& o, const PoseSampleData& s, int k, int p) -> double {
                             if (!ids_b.count(o.id))
                               throw_error(dir_b, "has no outfit " + o.id + " (expected the same outfits as " + dir_a + ")");
                             if (ob.id != o.id) ob = read_outfit(dir_b, o.id, true, same_sites);
                             if (p >= static_cast<int>(ob.samples.size()))
                               throw_error(dir_b + "/" + o.id, "has " + std::to_string(ob.samples.size()) +
                                                                     " pose samples, expected at least " + std::to_string(p + 1));
                             const PoseSampleData& sb = ob.samples[p];
                             float dpose = 0;
                             for (int c = 0; c < 72; ++c) dpose = std::max(dpose, std::abs(sb.pose[c] - s.pose[c]));
                             if (dpose > 1e-5f || ob.garment_class != o.garment_class)
                               throw_error(dir_b + "/" + o.id, "pose sample " + std::to_string(p) +
                                                                     " is not the same outfit and pose as in " + dir_a);
                             if (s.points.empty() || sb.points.empty()) return -1;
                             if (!same_sites) return chamfer_of_clouds(s.points, sb.points);
                             if (ob.rest.faces != o.rest.faces || sb.vertices.size() != s.vertices.size()) {
                               ++other_mesh;  // no corresponding sites
                               return -1;
                             }
                             const SurfaceSites sites = sample_surface_sites(
                                 s.vertices, o.rest.faces, static_cast<int>(s.points.size() / 3),
                                 0x9e3779b9ull * (k + 1) + 7919ull * (p + 1));
                             return chamfer_of_clouds(surface_points(s.vertices, o.rest.faces, sites),
                                                      surface_points(sb.vertices, o.rest.faces, sites));
                           });
  out.skipped_other_mesh = other_mesh;
  return out;
}

}  // namespace pd
