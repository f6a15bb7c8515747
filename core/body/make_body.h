// Generator of the default body model (SMPL interface, see body_model.h):
// joints at human proportions, an implicit body (smooth union of tapered
// capsules and ellipsoids on the bones), marching cubes, relaxation on the
// implicit surface, skinning weights from bone regions smoothed over the mesh,
// shape blend shapes from a PCA of generated body proportions, a joint
// regressor fitted across those shapes, part labels, landmarks and the
// draping-network input. Plain C++ in double precision, single-threaded where
// order matters: the same options give byte-identical files.
#pragma once
#include <cstdint>
#include <string>

#include "core/body/body_model.h"

namespace pd {

class JobContext;

struct MakeBodyOptions {
  uint64_t seed = 0;             // shape samples of the PCA, drape sample list
  double voxel = 0.014;          // marching-cubes cell (m); ~12k vertices at 1.4 cm
  int shape_samples = 160;       // generated bodies for the shape PCA
  int num_betas = 10;
  int relax_iterations = 12;     // tangential relaxation steps on the implicit surface
  int weight_smoothing = 40;     // diffusion steps of the skinning weights
  double height = 1.70;          // mean standing height (m)

  // Reads the fields present in a JSON object file (assets/configs/make_body.json).
  static MakeBodyOptions from_json_file(const std::string& path);
};

BodyModel make_default_body(const MakeBodyOptions& options, JobContext* ctx = nullptr);

}  // namespace pd
