// `pointdrape bench export-mesh`: how well the reconstructed outfit mesh (outfit_mesh.h) matches
// the true garment, against the points it is built from. Per held-out sample of a garment data
// set (docs/FORMATS.md "Garment dataset"): the sample's stored 8192 surface points with normals
// oriented away from the sample's body -> Poisson + density trim -> 8192 points sampled uniformly
// on the mesh; both that sample and the input points are compared with a fresh uniform sample
// (another seed) of the true garment mesh by the squared Chamfer of core/drape/losses.h (both
// directions summed, m^2; the convention of eval-drape and eval-geometry). The points' figure is
// the sampling floor of the metric; the mesh adds its reconstruction error to it.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

#include "core/export/outfit_mesh.h"
#include "core/util/job.h"

namespace pd {

struct ExportMeshBenchOptions {
  std::string data;       // garment data set folder (e.g. the held-out split)
  int max_outfits = 0;    // 0 = all
  int max_poses = 1;      // poses per outfit (0 = all)
  OutfitMeshOptions mesh;
};

// JSON: chamfer_mesh_m2, chamfer_points_m2 (means), per_class {class: {mesh, points, samples}},
// samples, mean mesh vertices / faces, seconds per reconstruction.
nlohmann::json bench_export_mesh(const ExportMeshBenchOptions& options, JobContext* ctx = nullptr);

}  // namespace pd
