// Pose prior for body fitting: a Gaussian mixture over the 69 body-pose numbers
// (axis-angle of joints 1..23, radians), fitted with EM. Training poses: with a mocap pose
// file configured (`mocap_path`, written by `pointdrape convert-mocap`, core/io/mocap.h), the
// captured poses with a little Gaussian jitter, the joints the capture does not measure
// (kMocapUnmeasuredJoints) drawn from a broad zero-mean Gaussian, the left/right mirror of
// every pose, plus `mocap_mix_samples` synthetic poses (below); without one, the project's own synthetic poses (the named presets, random blends of
// pairs of presets, per-joint jitter, mirrors). Deterministic for a given config (seeded).
#pragma once
#include <array>
#include <string>
#include <vector>

#include <torch/types.h>

namespace pd {

struct PosePriorConfig {
  int components = 8;
  int samples = 2000;        // synthetic training poses (before mirroring)
  double jitter_rad = 0.12;  // per-joint std of the jitter added to each sample
  double covariance_reg = 1e-3;  // added to each covariance diagonal (rad^2)
  int em_iterations = 25;
  uint64_t seed = 0;
  std::string mocap_path;              // pose file (.npz); empty: the synthetic poses
  double mocap_jitter_rad = 0.03;      // per-joint std added to each captured pose
  double unmeasured_std_rad = 0.25;    // std of the joints the capture does not measure
  // With a mocap file: this many synthetic poses (and their mirrors) added to the captured ones,
  // the neutral photo poses (standing, A-pose) that motion capture of activities holds few of.
  int mocap_mix_samples = 0;
};

struct PosePrior {
  torch::Tensor means;      // (K,69) float32
  torch::Tensor prec_chol;  // (K,69,69) L with precision = L L^T
  torch::Tensor constants;  // (K) -log w_k + 0.5 log det Sigma_k, shifted so min = 0
  torch::Tensor weights;    // (K)

  // Max-mixture negative log-likelihood (up to a constant), >= 0:
  // min_k 0.5 |L_k^T (x - mu_k)|^2 + c_k. body_pose (N,69) -> (N). Differentiable.
  torch::Tensor operator()(const torch::Tensor& body_pose) const;
  bool defined() const { return means.defined(); }
};

// EM with k-means++ initialisation. poses (M,69). The result holds the K fitted
// components and their left/right mirrors (2K): exactly mirror-symmetric.
PosePrior fit_pose_prior(const torch::Tensor& poses, int components, double covariance_reg, int iterations,
                         uint64_t seed);
// The training poses described above: (M,69) (the mocap file's when config.mocap_path is set;
// pd::Error naming the file when it cannot be read).
torch::Tensor pose_prior_training_poses(const PosePriorConfig& config);
// Mirrors body poses left <-> right: (N,69) -> (N,69) (also (N,72) with the global orientation).
torch::Tensor mirror_pose(const torch::Tensor& pose);
// Built once per process (thread-safe) from the config.
const PosePrior& default_pose_prior(const PosePriorConfig& config = {});

}  // namespace pd
