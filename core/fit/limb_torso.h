// Limbs through the torso (issue 20, item 2): keypoints say nothing about depth, so a fit can put a
// forearm or hand inside the belly and still project onto its keypoints. The torso's core is an
// elliptic cylinder around the spine in the torso's own frame: from the pelvis joint up to the neck
// joint (extended below the pelvis by kTorsoBelowPelvis of that length), lateral axis from the
// right hip joint to the left one, semi-axes kTorsoCoreWidth and kTorsoCoreDepth times the
// hip-joint distance. On the generated body these are about 80% of the torso's surface (half-width
// 0.14-0.155 m, half-depth 0.10 m at hip distance 0.177 m), so an arm resting against the body or a
// hand on the belly is outside the core and only a limb that passes through the body is inside.
// The limb points: elbows, wrists, hands and the midpoints of the upper arms and forearms.
#pragma once
#include <torch/types.h>

#include "core/body/body.h"

namespace pd {

constexpr double kTorsoCoreWidth = 0.65, kTorsoCoreDepth = 0.45, kTorsoBelowPelvis = 0.15;
constexpr int kLimbTorsoPoints = 10;

// joints (B,24,3) in any frame -> (B,kLimbTorsoPoints) depth of each limb point inside the core,
// metres along the ray from the spine (0 outside), differentiable in the joints.
torch::Tensor limb_torso_depth(const torch::Tensor& joints);

// The deepest limb point of a posed body inside its torso core, metres (0 when none is inside).
double limb_torso_penetration_m(const Body& body, const BodyParams& params);

}  // namespace pd
