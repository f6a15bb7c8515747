// bench fit-stress: damaged keypoints and a turned view of the bundled sample's true body.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/eval/fit_stress.h"
#include "core/util/error.h"

TEST(FitStress, ABackViewIsFittedFacingAwayAndItsFaceIsHidden) {
  pd::FitStressOptions o;
  o.trials = 1;
  o.view_yaws_deg = {180};
  o.view_trials = 1;
  const nlohmann::json r = pd::bench_fit_stress(o);
  // From behind the face is hidden by the head: nose and eyes are not among the view's keypoints.
  ASSERT_EQ(r.at("view_keypoints").size(), 1u);
  const int visible = r.at("view_keypoints")[0].at("visible");
  EXPECT_LE(visible, 22);
  EXPECT_GE(visible, 15);
  for (const char* config : {"synthetic", "mocap", "mocap_front_start_only"}) {
    const auto& c = r.at(config);
    EXPECT_LT(c.at("clean_reproj_px").get<double>(), 5.0) << config;
    EXPECT_GT(c.at("joint_error_vs_clean_mm_mean").get<double>(), 0.0) << config;  // the damage changed the fit
    const auto& v = c.at("views")[0];
    EXPECT_EQ(v.at("yaw_deg"), 180.0);
    EXPECT_LT(v.at("facing_error_deg").get<double>(), 30.0) << config;
    EXPECT_LT(v.at("joint_error_vs_truth_mm").get<double>(), 120.0) << config;
    EXPECT_GT(v.at("outfit_chamfer_vs_truth_m2").get<double>(), 0.0) << config;
    EXPECT_LT(v.at("outfit_chamfer_vs_truth_m2").get<double>(), 0.02) << config;
  }
  o.drop = 1.5;
  EXPECT_THROW(pd::bench_fit_stress(o), pd::Error);
}
