// Body model with SMPL's interface (torch side). Shapes in comments:
// V vertices, F faces, J = 24 joints, B betas.
//
// Frame: metres, +Y up, the body faces +Z, its left side is +X, T-pose rest
// (SMPL's rest frame). Pose = 24 axis-angle vectors in the parent frame
// (joint 0 = global orientation), betas (B), translation (3).
#pragma once
#include <map>
#include <string>
#include <vector>

#include <torch/types.h>

#include "core/body/body.h"  // kNumJoints, kSmplParents, kSmplJointNames

namespace pd {

// Part labels stored per vertex in `parts`.
enum class BodyPart : int { Torso = 0, Head = 1, LeftHand = 2, RightHand = 3, LeftFoot = 4, RightFoot = 5,
                            LeftArm = 6, RightArm = 7, LeftLeg = 8, RightLeg = 9 };
constexpr int kNumBodyParts = 10;
// Part of the body a joint's skinning region belongs to (used for SMPL files
// without `parts`: each vertex gets the part of its dominant-weight joint).
BodyPart part_of_joint(int joint);

// Landmark names stored as keys `landmark_<name>` (a scalar vertex index each):
// nose, left_eye, right_eye, left_ear, right_ear, left_big_toe, left_small_toe,
// left_heel, right_big_toe, right_small_toe, right_heel.
extern const char* const kLandmarkNames[];
extern const int kNumLandmarkNames;

struct BodyModel {
  torch::Tensor v_template;   // (V,3) float32
  torch::Tensor shapedirs;    // (V,3,B) float32
  torch::Tensor posedirs;     // (V,3,207) float32, or undefined when the file has none
  torch::Tensor J_regressor;  // (J,V) float32 (dense)
  torch::Tensor weights;      // (V,J) float32 skinning weights, rows sum to 1
  torch::Tensor faces;        // (F,3) int64
  std::vector<int> parents;   // J, from kintree_table
  torch::Tensor parts;        // (V) int64 BodyPart labels (derived from weights if the file has none)
  std::map<std::string, int> landmarks;  // name -> vertex index (nose, eyes, ears, toes, heels)
  // Draping-network input (FACTS: head/hands/feet removed, edge midpoints added,
  // fixed 8192-sample list). Points are a linear function of the posed vertices:
  // point k = 0.5 * (v[drape_pairs[k,0]] + v[drape_pairs[k,1]]) (a vertex is a pair (i,i)).
  torch::Tensor drape_pairs;    // (P,2) int64, the densified cloud (P = kept vertices + kept edges)
  torch::Tensor drape_indices;  // (8192) int64 rows of drape_pairs
  std::string source;           // file it was loaded from

  int num_vertices() const { return static_cast<int>(v_template.size(0)); }
  int num_betas() const { return static_cast<int>(shapedirs.size(2)); }
};

// Loads a .npz with SMPL keys (v_template, shapedirs, posedirs optional,
// J_regressor, weights, kintree_table, f) plus optional parts, landmark_*,
// drape_pairs, drape_indices. Every wrong key/dtype/shape is a pd::Error
// naming the file, the key and the expected shape. float64 arrays are accepted
// and converted. When drape data is missing it is computed (compute_drape_input).
BodyModel load_body_model(const std::string& path);
void save_body_model(const BodyModel& model, const std::string& path);  // atomic, deterministic bytes

// default_body_path(): core/body/body.h.

struct LbsOutput {
  torch::Tensor vertices;  // (N,V,3)
  torch::Tensor joints;    // (N,J,3) posed joint positions
  // (N,J,4,4) skinning transforms (rest -> posed, translation included): a point
  // rigidly attached to joint j at rest position x goes to transforms[j] * [x;1].
  torch::Tensor transforms;
};

// Differentiable, batched linear blend skinning.
// betas (N,B') with B' <= B (undefined or B' = 0: mean shape), pose (N,J,3) or
// (N,72) axis-angle, trans (N,3) (undefined: zero). Computes in the promoted
// dtype of the inputs and the model (pass float64 inputs for float64 results).
LbsOutput lbs(const BodyModel& model, const torch::Tensor& betas, const torch::Tensor& pose,
              const torch::Tensor& trans);

// Rodrigues: (...,3) axis-angle -> (...,3,3), differentiable, safe at zero.
torch::Tensor axis_angle_to_matrix(const torch::Tensor& aa);

// Computes drape_pairs / drape_indices from parts and faces with a seed.
void compute_drape_input(BodyModel& model, uint64_t seed = 0);

// Draping-network input cloud from posed vertices (N,V,3) -> (N,8192,3)
// (or the full densified cloud when `all_points`).
torch::Tensor drape_points(const BodyModel& model, const torch::Tensor& vertices, bool all_points = false);

}  // namespace pd
