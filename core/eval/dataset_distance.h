// Distances on garment dataset folders (`pointdrape eval-drape` sampling floor,
// `pointdrape dataset-distance`): the metric's floor, and how far two datasets' drapes are.
#pragma once
#include <map>
#include <string>

namespace pd {

// The metric's floor on a dataset folder: for the samples eval_drape measures (poses from
// `fit_poses` on, at most max_outfits outfits when > 0), the Chamfer (same convention) between
// the stored surface points and an independent area-uniform resampling of the same simulated
// surface with as many points. A prediction exactly on the true surface scores about this.
struct SamplingFloor {
  double chamfer_m2 = 0;
  std::map<std::string, double> per_class;  // mean per garment class
  int64_t samples = 0;
  int64_t skipped_other_mesh = 0;  // dataset_distance with same_sites: samples of another garment mesh
};
SamplingFloor sampling_floor(const std::string& dataset_dir, int fit_poses, int max_outfits = 0);

// Chamfer (same convention) between the stored points of matching samples (same outfit id and
// sample index, which must have the same class and pose) of two datasets, from sample
// `skip_poses` on. Two sets generated with the same seed but a different schedule (e.g.
// schedule.history) measure how much the drape of a pose depends on how it was reached.
// With `same_sites` the two drapes (of the same garment mesh; samples whose meshes differ are
// left out and counted in skipped_other_mesh) are compared at the same
// surface points (sample_surface_sites on a's drape, put on both) instead of the stored points:
// the stored points are area-sampled per drape, so a drape whose triangle areas change a little
// gets other sample sites, which adds up to about the sampling floor even where the surface is
// the same; this mode gives exactly 0 there.
SamplingFloor dataset_distance(const std::string& dir_a, const std::string& dir_b, int skip_poses,
                               int max_outfits = 0, bool same_sites = false);

}  // namespace pd
