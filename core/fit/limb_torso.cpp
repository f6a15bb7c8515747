#include "core/fit/limb_torso.h"

#include <torch/torch.h>

#include "core/util/error.h"

namespace pd {

namespace {
// SMPL joints: the limb points' segments (from, to, fraction along) and the torso's frame.
constexpr int kPelvis = 0, kLeftHip = 1, kRightHip = 2, kNeck = 12;
struct LimbPoint {
  int from, to;
  float at;
};
constexpr LimbPoint kLimbPoints[kLimbTorsoPoints] = {
    {16, 18, 0.5f}, {17, 19, 0.5f},  // upper arms' midpoints
    {18, 18, 0.0f}, {19, 19, 0.0f},  // elbows
    {18, 20, 0.5f}, {19, 21, 0.5f},  // forearms' midpoints
    {20, 20, 0.0f}, {21, 21, 0.0f},  // wrists
    {22, 22, 0.0f}, {23, 23, 0.0f},  // hands
};
}  // namespace

torch::Tensor limb_torso_depth(const torch::Tensor& joints) {
  if (joints.dim() != 3 || joints.size(1) != kNumJoints || joints.size(2) != 3)
    throw_error("limb_torso_depth", "joints of shape (B,24,3) expected");
  auto J = [&](int j) { return joints.select(1, j); };  // (B,3)
  std::vector<torch::Tensor> pts;
  for (const auto& p : kLimbPoints) pts.push_back(J(p.from) + p.at * (J(p.to) - J(p.from)));
  auto X = torch::stack(pts, 1);  // (B,P,3)
  const float eps = 1e-8f;
  auto axis = J(kNeck) - J(kPelvis);
  auto length = axis.norm(2, -1, true).clamp_min(eps);  // (B,1)
  auto up = axis / length;
  auto hips = J(kLeftHip) - J(kRightHip);
  auto hip_distance = hips.norm(2, -1, true).clamp_min(eps);
  auto lateral = hips - (hips * up).sum(-1, true) * up;
  lateral = lateral / lateral.norm(2, -1, true).clamp_min(eps);
  auto forward = torch::cross(lateral, up, -1);  // the body's front (+z at rest)
  auto d = X - J(kPelvis).unsqueeze(1);  // (B,P,3)
  auto t = (d * up.unsqueeze(1)).sum(-1) / length;  // along the spine, 0 pelvis .. 1 neck
  auto x = (d * lateral.unsqueeze(1)).sum(-1), z = (d * forward.unsqueeze(1)).sum(-1);
  auto a = hip_distance * float(kTorsoCoreWidth), b = hip_distance * float(kTorsoCoreDepth);  // (B,1)
  auto r = ((x / a).pow(2) + (z / b).pow(2) + eps).sqrt();  // 1 on the core's surface
  auto rho = (x.pow(2) + z.pow(2) + eps).sqrt();
  // Depth along the ray from the spine: the surface's radius in this direction (rho / r, at most
  // the larger semi-axis a; on the spine itself the ratio is undefined) less rho.
  auto depth = torch::relu(1 - r) * torch::min(rho / r, a);
  auto inside_span = ((t > -float(kTorsoBelowPelvis)) & (t < 1)).to(depth.scalar_type());
  return depth * inside_span;
}

double limb_torso_penetration_m(const Body& body, const BodyParams& params) {
  const PosedBody posed = body.pose(params);
  auto j = torch::tensor(posed.joints).view({1, kNumJoints, 3});
  torch::NoGradGuard ng;
  return limb_torso_depth(j).max().item<double>();
}

}  // namespace pd
