// Point colours from a captured appearance (core/export/point_colors.h): an appearance file made
// here from the shipped renderer prior with descriptors that make the front and the back of the
// outfit differ; the colours come from its neural render, per point.
#include <gtest/gtest.h>

#include <iostream>

#include <torch/torch.h>

#include "core/appearance/appearance_file.h"
#include "core/body/body.h"
#include "core/drape/model_file.h"
#include "core/export/point_colors.h"
#include "core/fit/outfit_drape.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

TEST(ExportColors, AppearanceColoursComeFromTheNeuralRenderPerPoint) {
  const TempDir tmp("pd_export_colors");
  pd::Appearance a;
  a.renderer = pd::load_renderer(pd::default_renderer_prior_path(), &a.renderer_config);
  const int p = a.renderer_config.in_channels - 2;
  const pd::Body body(pd::default_body_path());
  const pd::DrapeModel dm = pd::load_drape_model(pd::default_drape_model_path());
  auto c = dm.codes[0].contiguous();
  a.code.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  a.betas.assign(10, 0.0f);
  a.body_fingerprint = pd::body_fingerprint(pd::default_body_path());
  a.body_name = "default.npz";
  a.drape_fingerprint = pd::body_fingerprint(pd::default_drape_model_path());
  // Descriptors: the points in front of the body (z > 0 on the a-pose) one vector, the others another.
  const pd::BodyParams pose = pd::pose_preset("a-pose");
  const std::vector<float> pts =
      pd::drape_outfit(pd::load_outfit_model("", pd::default_body_path()), body, pose, a.code);
  torch::manual_seed(3);
  const torch::Tensor front = torch::randn({p}) * 2, back = torch::randn({p}) * 2;
  a.point_descriptors = torch::zeros({int64_t(pts.size() / 3), p});
  for (size_t i = 0; i < pts.size() / 3; ++i) a.point_descriptors[int64_t(i)] = pts[3 * i + 2] > 0 ? front : back;
  a.body_descriptors = torch::zeros({body.num_vertices(), p});
  const std::string path = (tmp.dir / "look.pt").string();
  pd::save_appearance(a, path);

  const pd::AppearanceColors ac = pd::appearance_point_colors(path, "", "", pose, 4, 256);
  ASSERT_EQ(ac.rgb.size(), pts.size());
  ASSERT_EQ(ac.points.size(), pts.size());
  for (size_t i = 0; i < pts.size(); ++i) ASSERT_NEAR(ac.points[i], pts[i], 1e-5f);
  size_t seen = 0;
  double front_rgb[3] = {0, 0, 0}, back_rgb[3] = {0, 0, 0};
  size_t nf = 0, nb = 0;
  for (size_t i = 0; i < pts.size() / 3; ++i) {
    seen += ac.seen[i];
    if (!ac.seen[i]) continue;
    double* acc = pts[3 * i + 2] > 0 ? front_rgb : back_rgb;
    (pts[3 * i + 2] > 0 ? nf : nb)++;
    for (int k = 0; k < 3; ++k) acc[k] += ac.rgb[3 * i + k];
  }
  EXPECT_GT(seen, pts.size() / 3 / 3);  // four views see a good part (the rest: nearest seen colour)
  std::cout << "seen by a view: " << seen << " of " << pts.size() / 3 << "\n";
  ASSERT_GT(nf, 100u);
  ASSERT_GT(nb, 100u);
  double diff = 0;
  for (int k = 0; k < 3; ++k) diff = std::max(diff, std::abs(front_rgb[k] / nf - back_rgb[k] / nb));
  EXPECT_GT(diff, 5.0) << "front and back points, rendered from different descriptors, got the same colour";

  // A body-only appearance cannot colour points.
  a.point_descriptors = torch::Tensor();
  const std::string base = (tmp.dir / "baseline.pt").string();
  pd::save_appearance(a, base);
  EXPECT_TRUE(pd_test::has(pd_test::error_of([&] { pd::appearance_point_colors(base, "", "", pose); }), "baseline.pt"));
}
