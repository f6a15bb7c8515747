// eval-geometry on one generated held-out outfit: the single-image protocol runs end to end and
// reports consistent figures, among them the mask IoU's ceiling (the true garment scored as a fit is).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "core/eval/eval_geometry.h"
#include "tests/garment_set.h"
#include "tests/temp_dir.h"

TEST(EvalGeometry, OneOutfitReportsItsChamferThicknessAndTheIouCeiling) {
  TempDir t("pd_eval_geometry");
  pd::EvalGeometryOptions o;
  o.data = make_tiny_garment_set((t.dir / "holdout").string(), 1, 2, 3, "holdout");
  o.max_poses = 1;
  const nlohmann::json j = pd::eval_geometry(o);
  ASSERT_EQ(j["outfits"].get<int>(), 1) << j.dump(1);
  EXPECT_EQ(j["samples"].get<int>(), 1);
  for (const char* k : {"chamfer_m2", "baseline_chamfer_m2", "thickness_m", "true_thickness_m"}) {
    const double v = j[k].get<double>();
    EXPECT_TRUE(std::isfinite(v) && v > 0) << k << " " << v;
  }
  // The true garment, on the true body, splatted as the fit's points are: it covers nearly all of
  // its own cloth mask, and no fit does better than the truth by more than the splat's noise.
  const double ceiling = j["true_points_mask_iou"].get<double>(), iou = j["mask_iou"].get<double>();
  std::printf("mask IoU: the fit's %.3f, the true garment's %.3f\n", iou, ceiling);
  EXPECT_GT(ceiling, 0.8);
  EXPECT_LE(ceiling, 1.0);
  EXPECT_GT(iou, 0.3);
  EXPECT_LT(iou, ceiling + 0.05);
  const nlohmann::json& outfit = j["per_outfit"][0];
  EXPECT_DOUBLE_EQ(outfit["true_points_mask_iou"].get<double>(), ceiling);
  EXPECT_DOUBLE_EQ(j["per_class"][outfit["class"].get<std::string>()]["mask_iou"].get<double>(), iou);
}
