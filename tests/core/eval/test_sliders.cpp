// The shipped semantic sliders (assets/models/outfit_sliders.json, make-sliders kept them on the
// even half of each class's training codes) measured by eval-sliders on the odd half: each moves
// the garment feature it names, and more than the class's other features.
#include <gtest/gtest.h>

#include "core/eval/eval_sliders.h"
#include "core/garment/generate.h"
#include "core/util/error.h"
#include "tests/garment_set.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

namespace {

void expect_selective(const std::string& cls) {
  pd::EvalSlidersOptions o;
  o.only_class = cls;
  o.codes_per_class = 8;
  const nlohmann::json j = pd::eval_outfit_sliders(o);
  ASSERT_GE(j["sliders"].size(), 1u) << cls;
  for (const auto& s : j["sliders"]) {
    const std::string what = s["name"].get<std::string>() + " / " + cls;
    const std::string feature = s["feature"];
    EXPECT_GT(s["change_m"][feature].get<double>(), 0.005) << what << ": the feature it names grows by under 5 mm";
    EXPECT_GT(s["selectivity"].get<double>(), 1.0) << what << ": another feature changed more";
  }
}

}  // namespace

TEST(OutfitSlidersShipped, TrousersSlidersMoveTheirOwnFeatureMost) { expect_selective("trousers"); }

TEST(OutfitSlidersShipped, TshirtAndDressSlidersMoveTheirOwnFeatureMost) {
  expect_selective("tshirt");
  expect_selective("dress");
}

TEST(OutfitSlidersShipped, MeasuringRefusesBadOptionsAndUnknownClasses) {
  pd::EvalSlidersOptions o;
  o.only_class = "no such class";
  EXPECT_TRUE(pd_test::has(pd_test::error_of([&] { pd::eval_outfit_sliders(o); }), "no slider for class"));
  o.only_class = "trousers";
  o.amount = 0;
  EXPECT_TRUE(pd_test::has(pd_test::error_of([&] { pd::eval_outfit_sliders(o); }), "--amount"));
  o.amount = 0.5;
  o.half = 2;
  EXPECT_TRUE(pd_test::has(pd_test::error_of([&] { pd::eval_outfit_sliders(o); }), "--half"));
}

// make-sliders --data reads the parameters make-garments recorded: for a freshly made set, the same
// ones the generator draws again (what make-sliders uses without --data).
TEST(OutfitSliders, RecordedParametersAreTheOnesTheGeneratorDraws) {
  TempDir t("pd_sliders_params");
  const std::string data = make_tiny_garment_set((t.dir / "train").string(), 2, 1, 5);
  const pd::GarmentGenerator gen("", "");
  for (int i = 0; i < 2; ++i) {
    const std::string id = i == 0 ? "00000" : "00001";
    const nlohmann::json recorded = pd::recorded_outfit_params(data, id);
    EXPECT_EQ(recorded, gen.outfit_params(pd::split_seed(5, "train"), i)) << id;
    EXPECT_FALSE(recorded.contains("sequence"));
    EXPECT_TRUE(recorded["pieces"].is_array());
  }
  EXPECT_THROW(pd::recorded_outfit_params(data, "00002"), pd::Error);
}
