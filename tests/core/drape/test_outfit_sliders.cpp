// Semantic outfit sliders (core/drape/outfit_sliders.h): the regression recovers a parameter's
// direction in code space, a slider moves the regressed parameter by its per-unit change, the
// file round-trips and refuses codes of another model, the nearest class is the neighbours'.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/drape/outfit_sliders.h"
#include "core/garment/templates.h"
#include "core/util/files.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

namespace {

constexpr int kDim = 8;

// K codes uniform in [-0.3, 0.3]^8 (inside the unit ball); skirts whose length is
// 0.5 + 0.4 z0 and flare 20 + 30 z1 (+ small noise), and tops whose looseness is 0.02 + 0.03 z2.
struct Synthetic {
  std::vector<float> codes;
  std::vector<std::string> classes;
  std::vector<nlohmann::json> params;
};

Synthetic make_synthetic(int K, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> U(-0.3f, 0.3f);
  std::normal_distribution<double> noise(0.0, 0.002);
  Synthetic s;
  for (int i = 0; i < K; ++i) {
    std::vector<float> z(kDim);
    for (float& v : z) v = U(rng);
    s.codes.insert(s.codes.end(), z.begin(), z.end());
    nlohmann::json p;
    if (i % 2 == 0) {
      s.classes.push_back("skirt");
      p["pieces"] = {{{"type", "skirt"}, {"style", "a-line"}, {"length", 0.5 + 0.4 * z[0] + noise(rng)},
                      {"flare_deg", 20 + 30 * z[1] + noise(rng)}, {"ease", 0.03}, {"waist_pos", 0.5}}};
    } else {
      s.classes.push_back("top");
      p["pieces"] = {{{"type", "top"}, {"sleeves", "none"}, {"sleeve_length", 0.0}, {"length", 0.5},
                      {"looseness", 0.02 + 0.03 * z[2] + noise(rng)}}};
    }
    s.params.push_back(p);
  }
  return s;
}

double predicted_change(const std::vector<float>& direction, int axis, double coefficient) {
  return coefficient * direction[axis];
}

}  // namespace

TEST(OutfitSliders, TheRegressionRecoversEachParametersDirectionAndScale) {
  const Synthetic s = make_synthetic(400, 3);
  const pd::OutfitSliders sl = pd::fit_outfit_sliders(s.codes, kDim, s.classes, s.params, pd::load_garment_config());
  const pd::OutfitSlider* longer = sl.find("longer", "skirt");
  const pd::OutfitSlider* wider = sl.find("wider", "skirt");
  const pd::OutfitSlider* looser = sl.find("looser", "top");
  ASSERT_NE(longer, nullptr);
  ASSERT_NE(wider, nullptr);
  ASSERT_NE(looser, nullptr);
  EXPECT_EQ(longer->parameter, "skirt.length");
  EXPECT_EQ(wider->parameter, "skirt.flare_deg");
  EXPECT_EQ(looser->parameter, "top.looseness");
  EXPECT_EQ(longer->samples, 200);
  EXPECT_GT(longer->r2, 0.99);
  EXPECT_GT(longer->r2_heldout, 0.99);
  // skirt length range [0, 1] in garments.json -> half range 0.5 per unit.
  EXPECT_NEAR(longer->per_unit, 0.5, 1e-9);
  // One unit of the slider changes length = 0.5 + 0.4 z0 by per_unit: z0 moves by 0.5 / 0.4
  // (within the ridge's few-percent shrinkage).
  EXPECT_NEAR(predicted_change(longer->direction, 0, 0.4), longer->per_unit, 0.05 * longer->per_unit);
  for (int k = 1; k < kDim; ++k) EXPECT_LT(std::abs(longer->direction[k]), 0.05) << k;
  EXPECT_NEAR(predicted_change(wider->direction, 1, 30.0), wider->per_unit, 0.05 * wider->per_unit);
  EXPECT_NEAR(predicted_change(looser->direction, 2, 0.03), looser->per_unit, 0.05 * looser->per_unit);
  // The top has one sleeve length (0) only: no slider; the skirt has no sleeves at all.
  EXPECT_EQ(sl.find("longer sleeves", "top"), nullptr);
  EXPECT_EQ(sl.find("longer sleeves", "skirt"), nullptr);
  // Too few samples of a class: no slider.
  const pd::OutfitSliders few =
      pd::fit_outfit_sliders(s.codes, kDim, s.classes, s.params, pd::load_garment_config(), 1000);
  EXPECT_TRUE(few.sliders.empty());
}

TEST(OutfitSliders, ApplyingASliderMovesTheCodeAlongItsDirectionInsideTheBall) {
  pd::OutfitSlider s;
  s.name = "longer";
  s.direction = {0.5f, 0, 0, 0, 0, 0, 0, 0};
  const std::vector<float> z = {0.1f, 0.2f, 0, 0, 0, 0, 0, 0};
  const std::vector<float> up = pd::apply_outfit_slider(z, s, 0.4);
  EXPECT_NEAR(up[0], 0.3f, 1e-6);
  EXPECT_NEAR(up[1], 0.2f, 1e-6);
  const std::vector<float> far = pd::apply_outfit_slider(z, s, 10.0);
  double n2 = 0;
  for (float v : far) n2 += v * v;
  EXPECT_NEAR(n2, 1.0, 1e-5);
  EXPECT_NE(pd_test::error_of([&] { pd::apply_outfit_slider({0.f, 0.f}, s, 1.0); }).find("code has 2 numbers"),
            std::string::npos);
  EXPECT_NE(pd_test::error_of([&] { pd::apply_outfit_slider(z, s, NAN); }).find("finite"), std::string::npos);
}

TEST(OutfitSliders, TheFileRoundTripsAndRefusesAnotherModelsCodesAndMalformedRecords) {
  TempDir tmp("outfit_sliders");
  const Synthetic s = make_synthetic(200, 5);
  const pd::OutfitSliders sl = pd::fit_outfit_sliders(s.codes, kDim, s.classes, s.params, pd::load_garment_config());
  const std::string path = (tmp.dir / "sliders.json").string();
  pd::save_outfit_sliders(path, sl);
  const std::string fp = pd::outfit_codes_fingerprint(s.codes);
  const pd::OutfitSliders back = pd::load_outfit_sliders(path, fp);
  ASSERT_EQ(back.sliders.size(), sl.sliders.size());
  for (size_t i = 0; i < sl.sliders.size(); ++i) {
    EXPECT_EQ(back.sliders[i].name, sl.sliders[i].name);
    EXPECT_EQ(back.sliders[i].outfit_class, sl.sliders[i].outfit_class);
    EXPECT_EQ(back.sliders[i].direction, sl.sliders[i].direction);
  }
  std::vector<float> other = s.codes;
  other[0] += 1e-3f;
  EXPECT_NE(pd_test::error_of([&] { pd::load_outfit_sliders(path, pd::outfit_codes_fingerprint(other)); })
                .find("another draping model"),
            std::string::npos);
  nlohmann::json j = pd::outfit_sliders_to_json(sl);
  j["sliders"][0]["direction"].push_back(0.5);
  EXPECT_NE(pd_test::error_of([&] { pd::outfit_sliders_from_json(j, "x.json"); }).find("sliders[0].direction"),
            std::string::npos);
  j = pd::outfit_sliders_to_json(sl);
  j["sliders"][0]["name"] = "shinier";
  EXPECT_NE(pd_test::error_of([&] { pd::outfit_sliders_from_json(j, "x.json"); }).find("unknown slider"),
            std::string::npos);
  j = pd::outfit_sliders_to_json(sl);
  j["version"] = 2;
  EXPECT_NE(pd_test::error_of([&] { pd::outfit_sliders_from_json(j, "x.json"); }).find("version"), std::string::npos);
}

TEST(OutfitSliders, NearestClassIsTheNeighboursMajority) {
  // Two clusters in code space: skirts near +e0, tops near -e0.
  std::vector<float> codes;
  std::vector<std::string> classes;
  for (int i = 0; i < 10; ++i) {
    std::vector<float> z(kDim, 0.01f * i);
    z[0] = i < 5 ? 0.5f : -0.5f;
    codes.insert(codes.end(), z.begin(), z.end());
    classes.push_back(i < 5 ? "skirt" : "top");
  }
  std::vector<float> q(kDim, 0.0f);
  q[0] = 0.4f;
  EXPECT_EQ(pd::nearest_outfit_class(codes, classes, q, 5), "skirt");
  q[0] = -0.45f;
  EXPECT_EQ(pd::nearest_outfit_class(codes, classes, q, 5), "top");
  EXPECT_NE(pd_test::error_of([&] { pd::nearest_outfit_class(codes, classes, {0.f}, 5); }).find("codes must be"),
            std::string::npos);
}
