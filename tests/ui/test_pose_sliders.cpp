// The pose sliders' maths (ui/pose_sliders.h): XYZ Euler degrees <-> axis-angle.
#include <gtest/gtest.h>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <random>

#include "ui/pose_sliders.h"

using namespace pd::ui;

namespace {
glm::mat3 aa_matrix(const std::array<float, 3>& aa) {
  glm::vec3 v(aa[0], aa[1], aa[2]);
  float a = glm::length(v);
  return a < 1e-8f ? glm::mat3(1.0f) : glm::mat3_cast(glm::angleAxis(a, v / a));
}
}  // namespace

TEST(PoseSliders, EulerAndAxisAngleDescribeTheSameRotation) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ab(-170.0f, 170.0f), mid(-80.0f, 80.0f);
  for (int i = 0; i < 200; ++i) {
    const std::array<float, 3> e{ab(rng), mid(rng), ab(rng)};
    const auto aa = euler_deg_to_axis_angle(e);
    // R = Rx(a) Ry(b) Rz(c) built independently with glm quaternions.
    const glm::quat q = glm::angleAxis(glm::radians(e[0]), glm::vec3(1, 0, 0)) *
                        glm::angleAxis(glm::radians(e[1]), glm::vec3(0, 1, 0)) *
                        glm::angleAxis(glm::radians(e[2]), glm::vec3(0, 0, 1));
    const glm::mat3 expected = glm::mat3_cast(q), got = aa_matrix(aa);
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) ASSERT_NEAR(got[c][r], expected[c][r], 1e-4f) << i;
    const auto back = axis_angle_to_euler_deg(aa);
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(back[k], e[k], 0.05f) << i << " axis " << k;
  }
  // A pure rotation about X by 30 degrees.
  const auto aa = euler_deg_to_axis_angle({30, 0, 0});
  EXPECT_NEAR(aa[0], glm::radians(30.0f), 1e-5f);
  EXPECT_NEAR(aa[1], 0.0f, 1e-6f);
}
