#include "core/fit/pose_prior.h"

#include <chrono>
#include <cmath>
#include <mutex>
#include <random>

#include "core/body/body.h"
#include "core/io/mocap.h"
#include "core/util/error.h"
#include "core/util/log.h"

namespace pd {

namespace {
constexpr int kDim = 69;
// SMPL left/right joint pairs (joint ids, 0..23).
const int kMirrorPairs[][2] = {{1, 2}, {4, 5}, {7, 8}, {10, 11}, {13, 14}, {16, 17}, {18, 19}, {20, 21}, {22, 23}};
}  // namespace

torch::Tensor PosePrior::operator()(const torch::Tensor& body_pose) const {
  // d (N,K,69) -> y = L^T d: y_j = sum_i L_ij d_i.
  auto d = body_pose.unsqueeze(1) - means.unsqueeze(0);
  auto y = torch::einsum("nki,kij->nkj", {d, prec_chol});
  auto q = 0.5 * y.pow(2).sum(-1) + constants.unsqueeze(0);  // (N,K)
  return std::get<0>(q.min(1));
}

torch::Tensor mirror_pose(const torch::Tensor& pose) {
  bool full = pose.size(-1) == 72;
  auto p = full ? pose.reshape({-1, 24, 3}) : torch::cat({torch::zeros({pose.size(0), 1, 3}, pose.options()),
                                                          pose.reshape({-1, 23, 3})}, 1);
  auto idx = torch::arange(24, torch::kLong);
  for (auto& pr : kMirrorPairs) {
    idx[pr[0]] = pr[1];
    idx[pr[1]] = pr[0];
  }
  auto m = p.index_select(1, idx) * torch::tensor({1.0f, -1.0f, -1.0f}, pose.options());
  return full ? m.reshape({-1, 72}) : m.slice(1, 1).reshape({-1, 69});
}

namespace {
torch::Tensor mocap_training_poses(const PosePriorConfig& cfg) {
  MocapPoses mp = load_mocap_poses(cfg.mocap_path);
  const int n = int(mp.poses.size());
  std::mt19937_64 rng(cfg.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  bool unmeasured[24] = {};
  for (int j : kMocapUnmeasuredJoints) unmeasured[j] = true;
  auto out = torch::empty({n, kDim}, torch::kFloat32);
  auto a = out.accessor<float, 2>();
  for (int s = 0; s < n; ++s)
    for (int i = 0; i < kDim; ++i) {
      const int joint = 1 + i / 3;
      a[s][i] = unmeasured[joint] ? float(cfg.unmeasured_std_rad * gauss(rng))
                                  : float(mp.poses[s][3 + i] + cfg.mocap_jitter_rad * gauss(rng));
    }
  return torch::cat({out, mirror_pose(out)}, 0);
}
}  // namespace

torch::Tensor pose_prior_training_poses(const PosePriorConfig& cfg) {
  if (!cfg.mocap_path.empty()) {
    torch::Tensor captured = mocap_training_poses(cfg);
    if (cfg.mocap_mix_samples <= 0) return captured;
    PosePriorConfig synthetic = cfg;
    synthetic.mocap_path.clear();
    synthetic.samples = cfg.mocap_mix_samples;
    return torch::cat({captured, pose_prior_training_poses(synthetic)}, 0);
  }
  std::vector<std::array<float, 72>> presets;
  for (const auto& name : pose_preset_names()) presets.push_back(pose_preset(name).pose);
  if (presets.empty()) throw_error("pose prior", "no pose presets (assets/poses/presets.json)");
  std::mt19937_64 rng(cfg.seed);
  std::uniform_int_distribution<int> pick(0, int(presets.size()) - 1);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  auto out = torch::empty({cfg.samples, kDim}, torch::kFloat32);
  auto a = out.accessor<float, 2>();
  for (int s = 0; s < cfg.samples; ++s) {
    const auto& p0 = presets[pick(rng)];
    const auto& p1 = presets[pick(rng)];
    double t = unif(rng);
    for (int i = 0; i < kDim; ++i) {
      double v = (1 - t) * p0[3 + i] + t * p1[3 + i];
      a[s][i] = float(v + cfg.jitter_rad * gauss(rng));
    }
  }
  return torch::cat({out, mirror_pose(out)}, 0);
}

PosePrior fit_pose_prior(const torch::Tensor& poses_in, int K, double reg, int iterations, uint64_t seed) {
  torch::NoGradGuard ng;
  auto X = poses_in.to(torch::kFloat32).contiguous();
  const int64_t M = X.size(0), D = X.size(1);
  K = int(std::min<int64_t>(K, M));
  if (K < 1) throw_error("fit_pose_prior", "no training poses");
  // k-means++ seeding.
  std::mt19937_64 rng(seed);
  std::vector<int64_t> centres{int64_t(std::uniform_int_distribution<int64_t>(0, M - 1)(rng))};
  auto dmin = (X - X[centres[0]]).pow(2).sum(1);
  while (int(centres.size()) < K) {
    auto prob = dmin / dmin.sum();
    double r = std::uniform_real_distribution<double>(0.0, 1.0)(rng), acc = 0;
    auto pa = prob.accessor<float, 1>();
    int64_t c = M - 1;
    for (int64_t i = 0; i < M; ++i) {
      acc += pa[i];
      if (acc >= r) {
        c = i;
        break;
      }
    }
    centres.push_back(c);
    dmin = torch::minimum(dmin, (X - X[c]).pow(2).sum(1));
  }
  auto mu = X.index_select(0, torch::tensor(centres, torch::kLong)).clone();  // (K,D)
  auto var = (X - X.mean(0)).pow(2).mean();
  auto cov = (torch::eye(D, torch::kFloat32) * var).unsqueeze(0).repeat({K, 1, 1});
  auto w = torch::full({K}, 1.0 / K, torch::kFloat32);
  auto eye = torch::eye(D, torch::kFloat32);
  for (int it = 0; it < iterations; ++it) {
    // E-step: log N(x | mu_k, cov_k) + log w_k.
    auto L = torch::linalg::cholesky(cov);  // (K,D,D) cov = L L^T
    auto diff = X.unsqueeze(0) - mu.unsqueeze(1);  // (K,M,D)
    auto z = torch::linalg::solve_triangular(L, diff.transpose(1, 2), /*upper=*/false, /*left=*/true,
                                             /*unitriangular=*/false);  // (K,D,M)
    auto maha = z.pow(2).sum(1);  // (K,M)
    auto logdet = 2.0 * L.diagonal(0, 1, 2).log().sum(1);  // (K)
    auto logp = -0.5 * maha - 0.5 * logdet.unsqueeze(1) + w.log().unsqueeze(1);
    auto resp = torch::softmax(logp, 0);  // (K,M)
    // M-step.
    auto nk = resp.sum(1) + 1e-9;
    w = nk / M;
    mu = resp.mm(X) / nk.unsqueeze(1);
    auto d2 = X.unsqueeze(0) - mu.unsqueeze(1);
    cov = (resp.unsqueeze(2) * d2).transpose(1, 2).bmm(d2) / nk.view({K, 1, 1}) + reg * eye;
  }
  // Precision Cholesky: P = cov^-1 = L^-T L^-1, so with U = L^-T (upper), P = U U^T.
  auto L = torch::linalg::cholesky(cov);
  auto Linv = torch::linalg::solve_triangular(L, eye.expand({K, D, D}), false, true, false);
  PosePrior prior;
  prior.means = mu.to(torch::kFloat32);
  prior.prec_chol = Linv.transpose(1, 2).contiguous().to(torch::kFloat32);
  auto logdet = 2.0 * L.diagonal(0, 1, 2).log().sum(1);
  auto c = -w.log() + 0.5 * logdet;
  prior.constants = (c - c.min()).to(torch::kFloat32);
  prior.weights = w.to(torch::kFloat32);
  // Add the left/right mirror of every component so the prior is exactly
  // symmetric whatever EM converged to: for the mirror x' = P x (P a signed
  // permutation, P = P^T = P^-1) the component has mean P mu and precision
  // factor P L. Weights are shared with the original (halved), so the
  // constants are unchanged after the shift.
  auto mirrored_cols = mirror_pose(prior.prec_chol.transpose(1, 2).reshape({K * D, D})).reshape({K, D, D});
  prior.means = torch::cat({prior.means, mirror_pose(prior.means)}, 0).contiguous();
  prior.prec_chol = torch::cat({prior.prec_chol, mirrored_cols.transpose(1, 2)}, 0).contiguous();
  prior.constants = torch::cat({prior.constants, prior.constants}, 0);
  prior.weights = torch::cat({prior.weights, prior.weights}, 0) * 0.5f;
  return prior;
}

const PosePrior& default_pose_prior(const PosePriorConfig& cfg) {
  static std::mutex m;
  static PosePrior prior;
  static std::string key;
  std::lock_guard<std::mutex> lock(m);
  std::string k = cat(cfg.components, "/", cfg.samples, "/", cfg.jitter_rad, "/", cfg.covariance_reg, "/",
                      cfg.em_iterations, "/", cfg.seed, "/", cfg.mocap_path, "/", cfg.mocap_jitter_rad, "/",
                      cfg.unmeasured_std_rad, "/", cfg.mocap_mix_samples);
  if (!prior.defined() || k != key) {
    auto t0 = std::chrono::steady_clock::now();
    torch::Tensor poses = pose_prior_training_poses(cfg);
    prior = fit_pose_prior(poses, cfg.components, cfg.covariance_reg, cfg.em_iterations, cfg.seed);
    key = k;
    log_debug("pose prior: ", cfg.components, " components from ", poses.size(0),
              cfg.mocap_path.empty() ? " synthetic" : " captured", " poses in ",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), " s");
  }
  return prior;
}

}  // namespace pd
