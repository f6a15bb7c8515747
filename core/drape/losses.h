// Point-cloud losses with hand-written CPU kernels and custom autograd.
// Clouds are (B,N,3) float32 in metres.
#pragma once
#include <torch/types.h>

namespace pd {

// Squared Chamfer, both directions, per batch item (B):
//   mean_i min_j |a_i - b_j|^2  +  mean_j min_i |a_i - b_j|^2     (m^2, SUMMED over the two directions)
// Brute-force nearest neighbours; differentiable in a and b.
torch::Tensor chamfer_squared(const torch::Tensor& a, const torch::Tensor& b);

// Squared distance of each predicted point to the target's local surface, the plane through its
// nearest target point with that point's unit normal: mean_i ((p_i - t_nn(i)) . n_nn(i))^2 per
// batch item (B), m^2. pred (B,N,3), target and normals (B,M,3); differentiable in pred (the
// nearest neighbours are found without autograd). Unlike the Chamfer, it does not pull a point
// towards the nearest target sample along the surface, only onto it: a thin-surface term.
torch::Tensor surface_squared(const torch::Tensor& pred, const torch::Tensor& target, const torch::Tensor& normals);

// Nearest-neighbour squared distances a -> b: (B,N) values and (B,N) int64 indices (no autograd).
std::pair<torch::Tensor, torch::Tensor> nearest_squared(const torch::Tensor& a, const torch::Tensor& b);

struct AuctionOptions {
  float eps = 0.005f;  // bid increment on top of (best - second best), m^2
  int iterations = 50; // bidding rounds; leftovers are then force-assigned greedily
};

// Approximate EMD assignment by the (Jacobi, parallel) auction algorithm on
// squared distances: benefit(i,j) = -|pred_i - gt_j|^2 - price_j. Requires N == M.
// Returns per-point squared distances to the assigned point (B,N), with the
// gradient 2 (pred_i - gt_assigned) flowing to pred only.
torch::Tensor emd_assigned_squared(const torch::Tensor& pred, const torch::Tensor& gt, const AuctionOptions& opt = {});
// The assignment itself (B,N) int64: pred i -> gt index.
torch::Tensor emd_assignment(const torch::Tensor& pred, const torch::Tensor& gt, const AuctionOptions& opt = {});

// EMD loss per batch item (B): mean_i sqrt(assigned squared distance), in metres.
torch::Tensor emd_loss(const torch::Tensor& pred, const torch::Tensor& gt, const AuctionOptions& opt = {});

}  // namespace pd
