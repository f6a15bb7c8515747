// The Pose & Shape step's state functions (ui/pose.h) without a window.
#include <gtest/gtest.h>

#include <glm/glm.hpp>

#include "core/util/error.h"
#include "ui/app_state.h"

using namespace pd::ui;

TEST(PoseSliders, SetJointEulerUpdatesOnlyThatJoint) {
  AppState s;
  s.pose_dirty = false;
  set_joint_euler(s, 18, {0, -45, 0});
  EXPECT_TRUE(s.pose_dirty);
  EXPECT_NEAR(s.params.pose[18 * 3 + 1], glm::radians(-45.0f), 1e-5f);
  for (int i = 0; i < 72; ++i)
    if (i / 3 != 18) EXPECT_EQ(s.params.pose[i], 0.0f);
  EXPECT_THROW(set_joint_euler(s, 24, {0, 0, 0}), pd::Error);
}

TEST(PoseStep, UnknownPresetIsAnErrorAndKeepsThePose) {
  AppState s;
  s.params.pose[5] = 0.3f;
  EXPECT_FALSE(guarded(s, "preset", [&] { apply_preset(s, "no-such-preset"); }));
  EXPECT_EQ(s.params.pose[5], 0.3f);
  apply_preset(s, "t-pose");
  EXPECT_EQ(s.params.pose[5], 0.0f);
}
