// The pose prior trained on the shipped CMU motion capture (assets/poses/cmu_mocap.npz, written by
// `pointdrape convert-mocap`) with the shipped config's synthetic mix: natural poses score lower
// than implausible ones.
#include <gtest/gtest.h>

#include <torch/torch.h>

#include "core/body/body.h"
#include "core/fit/body_fit.h"
#include "core/fit/pose_prior.h"
#include "core/io/mocap.h"
#include "core/util/files.h"
#include "tests/test_util.h"

namespace {

torch::Tensor body_pose(const std::array<float, 72>& p) {
  return torch::from_blob(const_cast<float*>(p.data()) + 3, {1, 69}, torch::kFloat32).clone();
}
torch::Tensor body_pose(const pd::BodyParams& b) { return body_pose(b.pose); }

pd::PosePriorConfig mocap_config() {
  pd::PosePriorConfig c;
  c.mocap_path = pd::asset_path("poses/cmu_mocap.npz");
  return c;
}

}  // namespace

TEST(PosePriorMocap, ShippedConfigTrainsOnTheMocapFile) {
  pd::BodyFitOptions o = pd::load_body_fit_options();
  ASSERT_FALSE(o.pose_prior_mocap.empty());
  pd::MocapPoses mp = pd::load_mocap_poses(o.pose_prior_mocap);
  EXPECT_GT(mp.poses.size(), 3000u);
  pd::PosePriorConfig c = mocap_config();
  torch::Tensor x = pd::pose_prior_training_poses(c);
  EXPECT_EQ(x.size(0), 2 * int64_t(mp.poses.size()));  // the poses and their mirrors
  EXPECT_EQ(x.size(1), 69);
  EXPECT_TRUE(torch::isfinite(x).all().item<bool>());
  c.mocap_path = "/nonexistent/poses.npz";
  EXPECT_NE(pd_test::error_of([&] { pd::pose_prior_training_poses(c); }).find("poses.npz"), std::string::npos);
}

TEST(PosePriorMocap, NaturalPosesScoreLowerThanImplausibleOnes) {
  // The shipped prior: the captured poses mixed with the config's synthetic ones.
  pd::PosePriorConfig c = mocap_config();
  c.mocap_mix_samples = pd::load_body_fit_options().pose_prior_mocap_mix_samples;
  const pd::PosePrior& prior = pd::default_pose_prior(c);
  // Natural: the rest-ish A-pose, a walk, and held-out-like captured poses (every 97th).
  std::vector<torch::Tensor> natural = {body_pose(pd::pose_preset("a-pose")), body_pose(pd::pose_preset("walk"))};
  pd::MocapPoses mp = pd::load_mocap_poses(pd::asset_path("poses/cmu_mocap.npz"));
  for (size_t i = 0; i < mp.poses.size(); i += 97) natural.push_back(body_pose(mp.poses[i]));
  // Implausible, each from the A-pose: a knee bent backwards, an elbow bent backwards, the left arm
  // swung through the torso to the right side, a thigh twisted and splayed far out.
  auto from_apose = [&](int joint, float x, float y, float z) {
    pd::BodyParams b = pd::pose_preset("a-pose");
    b.pose[3 * joint] = x;
    b.pose[3 * joint + 1] = y;
    b.pose[3 * joint + 2] = z;
    return body_pose(b);
  };
  // `far`: also above the natural poses' 90th percentile. Hyperextended knees and elbows are not
  // (the mixed-in synthetic poses' jitter reaches them; the fit's bending prior covers them).
  struct Bad {
    std::string what;
    torch::Tensor pose;
    bool far;
  };
  std::vector<Bad> implausible = {
      {"left knee bent backwards 60 deg", from_apose(4, -1.05f, 0, 0), false},
      {"right knee bent backwards 60 deg", from_apose(5, -1.05f, 0, 0), false},
      {"left elbow bent backwards 80 deg", from_apose(18, 0, 1.4f, 0), false},
      {"left arm through the torso", from_apose(16, 0, 2.6f, 0), true},
      {"left thigh twisted 120 deg", from_apose(1, 0, 2.1f, 0), true},
  };
  torch::NoGradGuard ng;
  std::vector<double> v;
  for (const auto& n : natural) v.push_back(prior(n).item<double>());
  std::sort(v.begin(), v.end());
  const double median_natural = v[v.size() / 2], p90_natural = v[v.size() * 9 / 10];
  for (const auto& b : implausible) {
    const double s = prior(b.pose).item<double>();
    EXPECT_GT(s, 1.25 * median_natural) << b.what << ": " << s << " vs natural median " << median_natural;
    if (b.far) EXPECT_GT(s, p90_natural) << b.what << ": " << s << " vs natural 90th percentile " << p90_natural;
  }
  // Mirror symmetry holds for the mocap prior too.
  auto walk = body_pose(pd::pose_preset("walk"));
  EXPECT_NEAR(prior(walk).item<double>(), prior(pd::mirror_pose(walk)).item<double>(), 1e-3);
}
