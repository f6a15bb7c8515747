// Body fitting: recovers a known synthetic pose from its projected keypoints;
// pose prior basics; keypoint -> body mapping.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/fit/body_fit.h"
#include "core/fit/pose_prior.h"
#include "core/geom/rotation.h"
#include "core/util/error.h"

using namespace pd;

namespace {

const Body& test_body() {
  static Body body(default_body_path());
  return body;
}

// Joints in the camera frame, relative to the pelvis.
std::vector<std::array<double, 3>> camera_joints(const Body& body, const BodyParams& p, const Camera& cam) {
  PosedBody posed = body.pose(p);
  std::vector<std::array<double, 3>> out;
  auto root = cam.to_camera({posed.joints[0], posed.joints[1], posed.joints[2]});
  for (int j = 0; j < 24; ++j) {
    auto c = cam.to_camera({posed.joints[3 * j], posed.joints[3 * j + 1], posed.joints[3 * j + 2]});
    out.push_back({c[0] - root[0], c[1] - root[1], c[2] - root[2]});
  }
  return out;
}

}  // namespace

TEST(BodyFit, KeypointTargetsCoverBody25) {
  auto t = keypoint_targets(test_body());
  EXPECT_EQ(t[2].joint, 17);  // right shoulder
  EXPECT_EQ(t[13].joint, 4);  // left knee
  int landmarks = 0;
  for (int k : {0, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24}) landmarks += t[k].vertex >= 0;
  EXPECT_EQ(landmarks, 11) << "nose, eyes, ears, toes and heels map to landmark vertices";
}

TEST(BodyFit, PosePriorPrefersPresetsOverRandomPoses) {
  PosePriorConfig cfg;
  cfg.samples = 1000;
  cfg.em_iterations = 15;
  const PosePrior& prior = default_pose_prior(cfg);
  ASSERT_TRUE(prior.defined());
  EXPECT_NEAR(prior.weights.sum().item<float>(), 1.0f, 1e-4);
  BodyParams walk = pose_preset("walk");
  auto pw = torch::tensor(std::vector<float>(walk.pose.begin() + 3, walk.pose.end())).view({1, 69});
  torch::manual_seed(0);
  auto random = torch::randn({16, 69}) * 0.8;
  double p_walk = prior(pw).item<double>();
  double p_rand = prior(random).mean().item<double>();
  EXPECT_LT(p_walk * 5, p_rand);
  // Mirroring twice is the identity; the prior is mirror symmetric.
  EXPECT_TRUE(torch::allclose(mirror_pose(mirror_pose(pw)), pw));
  EXPECT_NEAR(prior(mirror_pose(pw)).item<double>(), p_walk, 1e-4 * (1 + p_walk));
  EXPECT_LT(prior(mirror_pose(pw)).item<double>() * 5, p_rand);
  auto rm = prior(mirror_pose(random)), r = prior(random);
  EXPECT_TRUE(torch::allclose(rm, r, 1e-4, 1e-4));
}

TEST(BodyFit, RecoversAKnownSyntheticPose) {
  const Body& body = test_body();
  BodyParams truth = pose_preset("walk");
  truth.pose[1] = 0.25f;  // turn a little
  truth.betas[0] = 0.6f;
  truth.betas[1] = -0.4f;
  PosedBody posed = body.pose(truth);
  double ymean = 0;
  for (int j = 0; j < 24; ++j) ymean += posed.joints[3 * j + 1] / 24.0;
  Camera cam = Camera::front_view(512, 512, 5000, 22.0);
  cam.t = {0.03, ymean, 22.0};
  auto proj = project_body_keypoints(body, truth, cam);
  PersonKeypoints kp;
  for (int k = 0; k < kBody25Count; ++k)
    if (std::isfinite(proj[k][0])) kp.points[k] = {float(proj[k][0]), float(proj[k][1]), 1.0f};

  BodyFitOptions opt = load_body_fit_options();
  Snapshot<BodyFitState> snap;
  BodyFitResult r = fit_body(body, kp, 512, 512, opt, nullptr, &snap);
  std::printf("body fit: reproj %.2f px, %.2f s, %d keypoints\n", r.reproj_px, r.seconds, r.used_keypoints);
  EXPECT_GT(snap.generation(), 5u);
  EXPECT_GE(r.used_keypoints, 18);
  EXPECT_LT(r.reproj_px, 3.0);
  // 3D: joints relative to the pelvis in the camera frame.
  auto a = camera_joints(body, truth, cam), b = camera_joints(body, r.params, r.camera);
  double err = 0;
  for (int j = 0; j < 24; ++j)
    err += std::sqrt(std::pow(a[j][0] - b[j][0], 2) + std::pow(a[j][1] - b[j][1], 2) + std::pow(a[j][2] - b[j][2], 2));
  err /= 24;
  std::printf("mean joint error (pelvis aligned): %.3f m\n", err);
  EXPECT_LT(err, 0.07);
  // The camera depth is close to the truth (torso-length initialisation + fit).
  EXPECT_NEAR(r.camera.t[2], 22.0, 2.5);
}

TEST(BodyFit, TooFewKeypointsIsAClearError) {
  PersonKeypoints kp;
  kp.points[2] = {100, 100, 1};
  kp.points[5] = {150, 100, 1};
  EXPECT_THROW(fit_body(test_body(), kp, 512, 512, BodyFitOptions{}), Error);
}

namespace {

// The body's forward direction (body +Z turned by the global orientation) in camera axes.
std::array<double, 3> camera_forward(const BodyParams& p, const Camera& cam) {
  const auto g = axis_angle_to_matrix(p.pose.data());
  const double f[3] = {g[2], g[5], g[8]};
  return {cam.R[0] * f[0] + cam.R[1] * f[1] + cam.R[2] * f[2], cam.R[3] * f[0] + cam.R[4] * f[1] + cam.R[5] * f[2],
          cam.R[6] * f[0] + cam.R[7] * f[1] + cam.R[8] * f[2]};
}

double facing_error_deg(const BodyParams& truth, const Camera& truth_cam, const BodyFitResult& r) {
  const auto a = camera_forward(truth, truth_cam), b = camera_forward(r.params, r.camera);
  return std::acos(std::clamp(a[0] * b[0] + a[1] * b[1] + a[2] * b[2], -1.0, 1.0)) * 180.0 / M_PI;
}

// The walk preset seen by a camera orbiting it by `yaw_deg`; keypoints of the face and of the far
// side that a detector would not see (`hidden`) left out.
PersonKeypoints orbit_keypoints(const BodyParams& truth, double yaw_deg, const std::vector<int>& hidden, Camera& cam) {
  const Body& body = test_body();
  const PosedBody posed = body.pose(truth);
  cam = Camera::orbit_view(512, 512, {posed.joints[0], posed.joints[1], posed.joints[2]}, 1.9, yaw_deg);
  const auto proj = project_body_keypoints(body, truth, cam);
  PersonKeypoints kp;
  for (int k = 0; k < kBody25Count; ++k)
    if (std::isfinite(proj[k][0]) && std::find(hidden.begin(), hidden.end(), k) == hidden.end())
      kp.points[k] = {float(proj[k][0]), float(proj[k][1]), 0.9f};
  return kp;
}

}  // namespace

TEST(BodyFit, BackAndSideViewsAreFittedFacingTheRightWay) {
  BodyParams truth = pose_preset("walk");
  truth.betas[0] = 0.3f;
  const BodyFitOptions opt = load_body_fit_options();
  ASSERT_GE(opt.init_yaws_deg.size(), 2u);
  struct View {
    double yaw;
    std::vector<int> hidden;
  };
  // Back: no nose or eyes. Its left side (camera at +X): the right eye, ear and arm hidden.
  for (const View& v : {View{180, {0, 15, 16}}, View{90, {3, 4, 15, 17}}, View{-90, {6, 7, 16, 18}}}) {
    Camera cam;
    const PersonKeypoints kp = orbit_keypoints(truth, v.yaw, v.hidden, cam);
    Snapshot<BodyFitState> snap;
    const BodyFitResult r = fit_body(test_body(), kp, 512, 512, opt, nullptr, &snap);
    const double err = facing_error_deg(truth, cam, r);
    // The live preview ends on the body kept, not on the last starting orientation tried.
    unsigned long seen = 0;
    BodyFitState last;
    ASSERT_TRUE(snap.take_if_newer(seen, last));
    for (int i = 0; i < 72; ++i) EXPECT_FLOAT_EQ(last.params.pose[i], r.params.pose[i]) << "view " << v.yaw << ", pose " << i;
    std::printf("view %.0f deg: facing error %.1f deg, reproj %.2f px, flipped %d\n", v.yaw, err, r.reproj_px,
                int(r.flipped));
    EXPECT_LT(err, 35.0) << "view " << v.yaw;
  }
}

TEST(BodyFit, StartingOrientationsAreChecked) {
  const std::string dir = ::testing::TempDir();
  for (const std::string bad : {"[]", "[0, 1, 2, 3, 4, 5, 6, 7, 8]", "[0, \"x\"]"}) {
    const std::string path = dir + "/fit_body_yaws.json";
    {
      std::ofstream f(path);
      f << "{\"version\": 1, \"init_yaws_deg\": " << bad << "}";
    }
    try {
      load_body_fit_options(path);
      ADD_FAILURE() << bad << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("init_yaws_deg"), std::string::npos) << e.what();
    }
  }
}
