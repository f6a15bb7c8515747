// eval-geometry on one generated held-out outfit: the single-image protocol runs end to end and
// reports consistent figures, among them the mask IoU's ceiling (the true garment scored as a fit is).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "core/eval/eval_geometry.h"
#include "core/garment/generate.h"
#include "tests/temp_dir.h"

TEST(EvalGeometry, OneOutfitReportsItsChamferThicknessAndTheIouCeiling) {
  TempDir t("pd_eval_geometry");
  pd::MakeGarmentsOptions g;
  g.outfits = 1;
  g.poses = 2;
  g.seed = 3;
  g.split = "holdout";
  g.threads = 1;
  g.out = (t.dir / "holdout").string();
  pd::make_garments(g);

  pd::EvalGeometryOptions o;
  o.data = g.out;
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
