// Held-out evaluation of the draping network (eval_drape).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <limits>
#include <nlohmann/json.hpp>

#include "core/drape/code_fit.h"
#include "core/drape/train.h"
#include "core/eval/eval_drape.h"
#include "tests/core/drape/drape_test_data.h"
#include "tests/test_util.h"

TEST(EvalDrape, FitCodeRecoversATrainingOutfit) {
  pd::DrapeData data = tiny_data(2, 2, 256, 1);
  pd::DrapeModel model = pd::make_drape_model(tiny_config(), 2, 0.1, 7);
  pd::train_drape(model, data, nullptr, tiny_train_options(60, 4, 256));
  pd::CodeFitOptions fo;
  fo.steps = 10;
  fo.points = 256;
  torch::Tensor z = pd::fit_code_3d(model, data, {2}, fo);  // outfit 1, pose 0
  ASSERT_EQ(z.numel(), 8);
  pd::DrapeEvalOptions eo;
  eo.fit_poses = 1;
  eo.fit = fo;
  eo.emd_eval = {0.001f, 200};
  auto j = nlohmann::json::parse(pd::eval_drape(model, data, eo));
  EXPECT_EQ(j["samples"].get<int>(), 2);
  EXPECT_LT(j["chamfer_m2"].get<double>(), 5e-3);
  EXPECT_TRUE(j["per_class_chamfer_m2"].contains("skirt"));
  // Cloud thickness of the prediction and of the truth, per class (this tiny set's clouds are a few
  // hundred points, so 16 neighbours span a good part of the garment: centimetres, not millimetres).
  for (const char* key : {"per_class_thickness_m", "per_class_true_thickness_m"}) {
    ASSERT_TRUE(j[key].contains("skirt")) << key;
    EXPECT_GT(j[key]["skirt"].get<double>(), 1e-5) << key;
    EXPECT_LT(j[key]["skirt"].get<double>(), 0.2) << key;
  }
  EXPECT_NEAR(j["per_class_thickness_ratio"]["skirt"].get<double>(),
              j["per_class_thickness_m"]["skirt"].get<double>() / j["per_class_true_thickness_m"]["skirt"].get<double>(),
              1e-9);
  // One entry per outfit; the overall figure is their sample-weighted mean.
  ASSERT_EQ(j["per_outfit"].size(), 2u);
  double sum = 0;
  for (const auto& o : j["per_outfit"]) sum += o["chamfer_m2"].get<double>() * o["poses"].get<int>();
  EXPECT_NEAR(sum / 2, j["chamfer_m2"].get<double>(), 1e-9);
  // The fitting poses' figure: one fitting pose per outfit, so it is the mean of the outfits'.
  const double fit_mean =
      (j["per_outfit"][0]["fit_chamfer_m2"].get<double>() + j["per_outfit"][1]["fit_chamfer_m2"].get<double>()) / 2;
  EXPECT_NEAR(fit_mean, j["fit_chamfer_m2"].get<double>(), 1e-9);
  EXPECT_GT(j["fit_chamfer_m2"].get<double>(), 0);
  EXPECT_LT(j["fit_chamfer_m2"].get<double>(), 5e-3);
  EXPECT_TRUE(j["per_class_fit_chamfer_m2"].contains("skirt"));
  EXPECT_EQ(j["per_outfit"][1]["id"].get<std::string>(), data.outfit_ids[1]);
}

// A model whose output is not finite (NaN weights, set in memory: the loader refuses them in a
// file) gives NaN metrics, which eval-drape refuses with an error naming the model and a metric.
TEST(EvalDrape, NonFiniteMetricsAreRefusedNamingTheModel) {
  pd::DrapeData data = tiny_data(2, 2, 128, 1);
  pd::DrapeModel model = pd::make_drape_model(tiny_config(), 2, 0.1, 7);
  {
    torch::NoGradGuard ng;
    for (auto& p : model.net->parameters()) p.fill_(std::numeric_limits<float>::quiet_NaN());
  }
  pd::DrapeEvalOptions eo;
  eo.fit_poses = 1;
  eo.fit.steps = 2;
  eo.fit.points = 128;
  eo.emd = false;
  std::string result;
  const std::string run_error = pd_test::error_of([&] { result = pd::eval_drape(model, data, eo); });
  if (run_error.empty()) {
    const std::string e = pd_test::error_of([&] { pd::check_eval_drape_finite(result, "nan_model.pt"); });
    EXPECT_NE(e.find("nan_model.pt: the draping network's output is not finite (NaN/inf; metric '"), std::string::npos)
        << e << " (result " << result << ")";
  } else {
    EXPECT_NE(run_error.find("not finite"), std::string::npos) << run_error;
  }
  // A finite result passes.
  EXPECT_EQ(pd_test::error_of([&] { pd::check_eval_drape_finite(R"({"chamfer_m2": 0.001, "per_class": {"a": 2}})", "m.pt"); }), "");
}
