// Limbs through the torso (core/fit/limb_torso.h): the depth of the arm points inside the torso's
// core is zero for natural poses and large for an arm folded into the belly; the body fit's torso
// term keeps a fitted forearm out of the body that keypoints alone would leave inside it.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "core/body/body.h"
#include "core/fit/body_fit.h"
#include "core/fit/limb_torso.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

using namespace pd;

namespace {

const Body& test_body() {
  static Body body(default_body_path());
  return body;
}

// The right arm hanging down and the forearm folded across the belly, through it: the shoulder
// turned about the body's z axis, the elbow further about it.
BodyParams arm_through_belly() {
  BodyParams p;
  p.pose[3 * 17 + 2] = 1.25f;  // right shoulder: arm down
  p.pose[3 * 19 + 2] = 1.6f;   // right elbow: forearm inwards
  p.pose[3 * 16 + 2] = -1.25f; // left shoulder: arm down, at the side (not folded)
  return p;
}

PersonKeypoints front_keypoints(const BodyParams& truth, Camera& cam) {
  const PosedBody posed = test_body().pose(truth);
  double ymean = 0;
  for (int j = 0; j < 24; ++j) ymean += posed.joints[3 * j + 1] / 24.0;
  cam = Camera::front_view(512, 512, 5000, 22.0);
  cam.t = {0.0, ymean, 22.0};
  const auto proj = project_body_keypoints(test_body(), truth, cam);
  PersonKeypoints kp;
  for (int k = 0; k < kBody25Count; ++k)
    if (std::isfinite(proj[k][0])) kp.points[k] = {float(proj[k][0]), float(proj[k][1]), 1.0f};
  return kp;
}

}  // namespace

TEST(LimbTorso, NaturalPosesAreOutsideAndAFoldedArmIsInside) {
  // Every shipped pose preset keeps its arms out of the torso's core.
  for (const auto& name : pose_preset_names())
    EXPECT_EQ(limb_torso_penetration_m(test_body(), pose_preset(name)), 0.0) << name;
  EXPECT_EQ(limb_torso_penetration_m(test_body(), BodyParams{}), 0.0);
  // The forearm folded into the belly is deep inside (the core's half-depth is about 8 cm).
  const double folded = limb_torso_penetration_m(test_body(), arm_through_belly());
  EXPECT_GT(folded, 0.04);
  // A point on the spine is as deep as the core's surface is far; moved out along the body's
  // forward axis it surfaces at the core's half-depth (0.45 of the hip-joint distance).
  const PosedBody rest = test_body().pose(BodyParams{});
  auto j = torch::tensor(rest.joints).view({1, 24, 3});
  const double hip = (j[0][1] - j[0][2]).norm().item<double>();
  auto mid = 0.5 * (j[0][0] + j[0][12]);
  for (double z : {0.2, 0.6, 0.99, 1.01, 1.5}) {  // (on the spine itself the direction is undefined)
    auto moved = j.clone();
    moved[0][21] = mid + torch::tensor({0.0f, 0.0f, float(z * kTorsoCoreDepth * hip)});
    const double depth = limb_torso_depth(moved)[0][7].item<double>();  // the right wrist
    EXPECT_NEAR(depth, std::max(0.0, (1.0 - z) * kTorsoCoreDepth * hip), 1e-4) << z;
  }
  // It is differentiable: the gradient pushes the wrist out, forwards.
  auto moved = j.clone();
  moved[0][21] = mid + torch::tensor({0.0f, 0.0f, float(0.3 * kTorsoCoreDepth * hip)});
  moved.set_requires_grad(true);
  limb_torso_depth(moved).sum().backward();
  EXPECT_LT(moved.grad()[0][21][2].item<double>(), 0.0);
  EXPECT_THROW(limb_torso_depth(torch::zeros({1, 23, 3})), Error);
}

TEST(LimbTorso, TheFitKeepsAForearmOutOfTheBody) {
  // Seen from the front, a forearm through the belly projects where one in front of it would: the
  // keypoints cannot tell them apart. A fit that starts inside (a tracked video's previous frame
  // gone wrong) stays there on keypoints alone (the pose prior off: with it, this implausible
  // fold is left anyway); the torso term moves the forearm out of the body on the same keypoints.
  Camera cam;
  const BodyParams folded = arm_through_belly();
  const PersonKeypoints kp = front_keypoints(folded, cam);
  BodyFitOptions off = load_body_fit_options();
  off.torso_weights = {0, 0, 0, 0};
  off.pose_prior_weights = {0, 0, 0, 0};
  BodyFitOptions on = off;
  on.torso_weights = load_body_fit_options().torso_weights;
  ASSERT_GT(on.torso_weights[3], 0.0);
  BodyFitStart start;
  start.params = folded;
  start.cam_t = cam.t;
  const BodyFitResult a = fit_body(test_body(), kp, 512, 512, off, nullptr, nullptr, nullptr, &start);
  const BodyFitResult b = fit_body(test_body(), kp, 512, 512, on, nullptr, nullptr, nullptr, &start);
  std::printf("from the folded arm: without the torso term %.1f mm inside, %.2f px; with it %.1f mm, %.2f px\n",
              1e3 * a.limb_torso_m, a.reproj_px, 1e3 * b.limb_torso_m, b.reproj_px);
  EXPECT_NEAR(a.limb_torso_m, limb_torso_penetration_m(test_body(), a.params), 1e-9);
  EXPECT_GT(a.limb_torso_m, 0.02);
  EXPECT_LT(b.limb_torso_m, 0.01);
  EXPECT_LT(b.reproj_px, 4.0);
  // From the rest pose, with the shipped config, the fit finds an arm in front of the body.
  const BodyFitResult c = fit_body(test_body(), kp, 512, 512, load_body_fit_options());
  EXPECT_LT(c.limb_torso_m, 0.01);
  EXPECT_LT(c.reproj_px, 4.0);
}

TEST(LimbTorso, TorsoWeightsInTheConfigAreChecked) {
  const TempDir tmp("pd_limb_torso_config");
  const std::string path = (tmp.dir / "fit_body.json").string();
  for (const char* bad : {"[0, -1, 10, 10]", "[0, 10, 10]", "\"ten\""}) {
    write_file_atomic(path, std::string("{\"version\": 1, \"torso_weights\": ") + bad + "}");
    const std::string e = pd_test::error_of([&] { load_body_fit_options(path); });
    EXPECT_NE(e.find("torso_weights"), std::string::npos) << bad << ": " << e;
  }
  write_file_atomic(path, "{\"version\": 1, \"torso_weights\": [0, 1, 2, 3]}");
  EXPECT_EQ(load_body_fit_options(path).torso_weights[3], 3.0);
}
