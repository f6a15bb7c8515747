// Draping-network data: posed body drape points (core/body lbs + drape_points) paired
// with the garment surface points, from a garment dataset folder, and the batches the
// trainer, the code fit and the evaluation feed the network.
#pragma once
#include <string>
#include <vector>

#include <torch/torch.h>

#include "core/drape/network.h"

namespace pd {

struct BodyModel;

// S samples of K outfits, world frame, metres.
struct DrapeData {
  torch::Tensor body_points;    // (S,N,3) draping-network input (posed body drape points)
  torch::Tensor global_orient;  // (S,3) pose[0:3]
  torch::Tensor targets;        // (S,M,3) garment surface points
  torch::Tensor target_normals; // (S,M,3) unit normals of the targets' local planes, or undefined (compute_target_normals)
  torch::Tensor outfit;         // (S) int64 outfit index in [0,K)
  std::vector<std::string> outfit_ids, outfit_classes;  // K
  int64_t num_samples() const { return body_points.defined() ? body_points.size(0) : 0; }
  int64_t num_outfits() const { return static_cast<int64_t>(outfit_ids.size()); }
};

// Rows `rows` of data -> canonical-frame inputs with `P` sampled points (all when P >= N).
struct DrapeBatch {
  torch::Tensor body_c;   // (b,P,3) canonical body points
  torch::Tensor target;   // (b,Pt,3) world targets
  torch::Tensor target_normal;  // (b,Pt,3) their normals when the data has them, else undefined
  CanonicalFrame frame;
};
// Samples P of the N body points (and of the M targets when `sample_targets`) with torch's
// generator (torch::randperm), so the caller's seed fixes the draw.
DrapeBatch make_drape_batch(const DrapeData& d, const torch::Tensor& rows, int64_t P, bool sample_targets);

// Fills d.target_normals: per sample, each target point's k-nearest-neighbour plane normal
// (core/geom/cloud_surface.h cloud_normals), in parallel over samples.
void compute_target_normals(DrapeData& d, int k = 16);

// The sample rows of each outfit: (K) lists of indices into d, in sample order.
std::vector<std::vector<int64_t>> rows_by_outfit(const DrapeData& d);

// Loads every outfit of `dir` (at most max_outfits when > 0). Throws pd::Error
// when the folder is not a dataset or the data do not fit the body model.
DrapeData load_drape_data(const std::string& dir, const BodyModel& body, int max_outfits = 0);

}  // namespace pd
