// The wardrobe (core/fit/wardrobe.h): outfits saved, listed, applied and replaced atomically;
// blending is continuous in the draped cloud; a top and a bottom combine at the waist.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "core/body/body.h"
#include "core/drape/drape.h"
#include "core/fit/wardrobe.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace {

pd::WardrobeItem item(const std::string& name, std::vector<float> code) {
  pd::WardrobeItem it;
  it.name = name;
  it.code = std::move(code);
  it.outfit_class = "skirt";
  it.source = "designed";
  return it;
}

pd::ImageU8 tiny_image() {
  pd::ImageU8 im;
  im.width = 4;
  im.height = 4;
  im.channels = 3;
  im.data.assign(4 * 4 * 3, 128);
  return im;
}

// Symmetric mean nearest-point distance of every 4th point of each cloud (set-level: the
// network's outputs are a cloud, not tracked points).
double cloud_distance(const std::vector<float>& a, const std::vector<float>& b) {
  auto one_way = [](const std::vector<float>& p, const std::vector<float>& q) {
    double sum = 0;
    int n = 0;
    for (size_t i = 0; i < p.size(); i += 12, ++n) {
      double best = 1e30;
      for (size_t j = 0; j < q.size(); j += 12) {
        const double dx = p[i] - q[j], dy = p[i + 1] - q[j + 1], dz = p[i + 2] - q[j + 2];
        best = std::min(best, dx * dx + dy * dy + dz * dz);
      }
      sum += std::sqrt(best);
    }
    return n ? sum / n : 0.0;
  };
  return 0.5 * (one_way(a, b) + one_way(b, a));
}

double max_point_distance(const std::vector<float>& a, const std::vector<float>& b) {
  double m = 0;
  for (size_t i = 0; i < a.size(); i += 3) {
    const double dx = a[i] - b[i], dy = a[i + 1] - b[i + 1], dz = a[i + 2] - b[i + 2];
    m = std::max(m, std::sqrt(dx * dx + dy * dy + dz * dz));
  }
  return m;
}

}  // namespace

TEST(Wardrobe, SavedOutfitsListLoadAndAReSaveReplacesTheOldOne) {
  TempDir tmp("wardrobe_roundtrip");
  const std::string w = (tmp.dir / "wardrobe").string();
  EXPECT_TRUE(pd::list_wardrobe(w).empty());  // a missing wardrobe is empty
  const std::string appearance = (tmp.dir / "look.pt").string();
  std::ofstream(appearance) << "appearance bytes";
  pd::save_wardrobe_item(w, item("red skirt", {0.1f, 0.2f, 0.3f, 0, 0, 0, 0, 0}), tiny_image(), appearance);
  pd::save_wardrobe_item(w, item("blue-dress_2", {0.5f, 0, 0, 0, 0, 0, 0, -0.1f}), tiny_image());
  std::vector<pd::WardrobeItem> all = pd::list_wardrobe(w);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].name, "blue-dress_2");
  EXPECT_EQ(all[1].name, "red skirt");
  EXPECT_EQ(all[1].code, (std::vector<float>{0.1f, 0.2f, 0.3f, 0, 0, 0, 0, 0}));
  EXPECT_EQ(all[1].appearance, "appearance.pt");
  EXPECT_TRUE(fs::is_regular_file(fs::path(all[1].folder) / "appearance.pt"));
  EXPECT_TRUE(fs::is_regular_file(fs::path(all[1].folder) / "thumbnail.png"));
  EXPECT_FALSE(all[1].created.empty());
  EXPECT_TRUE(all[0].appearance.empty());

  // Re-save under the same name: the new code, no leftovers of the old item or the staging.
  pd::save_wardrobe_item(w, item("red skirt", {0.9f, 0, 0, 0, 0, 0, 0, 0}), tiny_image());
  all = pd::list_wardrobe(w);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_FLOAT_EQ(all[1].code[0], 0.9f);
  EXPECT_TRUE(all[1].appearance.empty());
  int entries = 0;
  for (const auto& e : fs::directory_iterator(w)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 2);

  pd::remove_wardrobe_item(w, "red skirt");
  EXPECT_EQ(pd::list_wardrobe(w).size(), 1u);
  EXPECT_NE(pd_test::error_of([&] { pd::remove_wardrobe_item(w, "red skirt"); }).find("no such outfit"),
            std::string::npos);
}

TEST(Wardrobe, AFailedSaveKeepsTheOldOutfitAndBadItemsAreRefusedOrSkipped) {
  TempDir tmp("wardrobe_bad");
  const std::string w = (tmp.dir / "wardrobe").string();
  pd::save_wardrobe_item(w, item("coat", {0.3f, 0, 0, 0, 0, 0, 0, 0}), tiny_image());
  // The appearance to copy is missing: the save fails, the old outfit stays whole.
  EXPECT_NE(pd_test::error_of([&] {
              pd::save_wardrobe_item(w, item("coat", {0.7f, 0, 0, 0, 0, 0, 0, 0}), tiny_image(),
                                     (tmp.dir / "missing.pt").string());
            }).find("missing.pt"),
            std::string::npos);
  std::vector<pd::WardrobeItem> all = pd::list_wardrobe(w);
  ASSERT_EQ(all.size(), 1u);
  EXPECT_FLOAT_EQ(all[0].code[0], 0.3f);
  int entries = 0;
  for (const auto& e : fs::directory_iterator(w)) entries += e.path().filename().string()[0] == '.' ? 100 : 1;
  EXPECT_EQ(entries, 1);  // no staging folder left behind

  EXPECT_NE(pd_test::error_of([&] { pd::save_wardrobe_item(w, item("a/b", {0.f}), tiny_image()); })
                .find("only letters"),
            std::string::npos);
  EXPECT_NE(pd_test::error_of([&] { pd::save_wardrobe_item(w, item(".hidden", {0.f}), tiny_image()); })
                .find("must not start"),
            std::string::npos);
  EXPECT_NE(pd_test::error_of([&] { pd::save_wardrobe_item(w, item("nan", {NAN}), tiny_image()); }).find("NaN"),
            std::string::npos);

  // A malformed item folder is skipped by list (the others still show) and named by load.
  fs::create_directories(fs::path(w) / "broken");
  std::ofstream(fs::path(w) / "broken" / "outfit.json") << "{\"version\": 1, \"name\": \"broken\", \"code\": [1e39]}";
  all = pd::list_wardrobe(w);
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].name, "coat");
  const std::string err = pd_test::error_of([&] { pd::load_wardrobe_item((fs::path(w) / "broken").string()); });
  EXPECT_NE(err.find("outfit.json"), std::string::npos) << err;
}

TEST(Wardrobe, BlendingIsContinuousInTheDrapedCloud) {
  pd::Body body(pd::default_body_path());
  pd::Draper draper;
  draper.load("", pd::default_body_path());
  ASSERT_GE(draper.num_training_codes(), 2);
  const std::vector<float> a = draper.training_code(0), b = draper.training_code(1);
  const pd::PosedBody posed = body.pose(pd::BodyParams{});
  const std::vector<float> bp = body.drape_points(posed);
  auto cloud = [&](double t) { return draper.drape(pd::blend_outfit_codes(a, b, t), bp, {0.f, 0.f, 0.f}); };
  const std::vector<float> c0 = cloud(0.0), c1 = cloud(1.0);
  EXPECT_LT(max_point_distance(c0, draper.drape(a, bp, {0.f, 0.f, 0.f})), 1e-6);
  const double whole = cloud_distance(c0, c1);
  ASSERT_GT(whole, 0.01);  // two different outfits
  // Steps of 0.05 in t change the cloud by a fraction of the whole change, and a step 10x
  // smaller changes it much less.
  double largest_step = 0;
  std::vector<float> prev = c0;
  for (int k = 1; k <= 20; ++k) {
    const std::vector<float> c = cloud(0.05 * k);
    largest_step = std::max(largest_step, cloud_distance(prev, c));
    prev = c;
  }
  const double tiny = cloud_distance(cloud(0.5), cloud(0.505));
  EXPECT_LT(largest_step, 0.35 * whole);
  EXPECT_LT(tiny, 0.35 * largest_step);
  EXPECT_NE(pd_test::error_of([&] { pd::blend_outfit_codes(a, {0.f}, 0.5); }).find("the same"), std::string::npos);
}

TEST(Wardrobe, ATopAndABottomCombineAtTheWaist) {
  pd::Body body(pd::default_body_path());
  const pd::PosedBody posed = body.pose(pd::BodyParams{});
  const float waist_y = posed.joints[3 * 3 + 1];
  // Two clouds: every point 10 cm above the waist, and every point 10 cm below it.
  std::vector<float> high, low;
  for (int i = 0; i < 100; ++i) {
    high.insert(high.end(), {0.001f * i, waist_y + 0.1f, 0.f});
    low.insert(low.end(), {0.001f * i, waist_y - 0.1f, 0.f});
  }
  // The top's lower half and the bottom's upper half are dropped.
  std::vector<float> top = high, bottom = low;
  top.insert(top.end(), low.begin(), low.begin() + 30);
  bottom.insert(bottom.end(), high.begin(), high.begin() + 30);
  const std::vector<float> both = pd::combine_top_and_bottom(top, bottom, posed.joints);
  ASSERT_EQ(both.size(), high.size() + low.size());
  int above = 0;
  for (size_t i = 0; i < both.size(); i += 3) above += both[i + 1] > waist_y;
  EXPECT_EQ(above, 100);
  // Swapped: the top's points are all below, the bottom's all above the waist -> nothing.
  EXPECT_TRUE(pd::combine_top_and_bottom(low, high, posed.joints).empty());
}

TEST(Wardrobe, TheThumbnailShowsTheOutfitOnTheBody) {
  pd::Body body(pd::default_body_path());
  pd::Draper draper;
  draper.load("", pd::default_body_path());
  const pd::ImageU8 im = pd::wardrobe_thumbnail(body, draper, draper.training_code(0), 96);
  ASSERT_EQ(im.width, 96);
  ASSERT_EQ(im.height, 96);
  // Not one flat colour: the body and the points differ from the background.
  std::set<int> colours;
  for (size_t i = 0; i + 2 < im.data.size(); i += im.channels)
    colours.insert(im.data[i] << 16 | im.data[i + 1] << 8 | im.data[i + 2]);
  EXPECT_GT(colours.size(), 10u);
  EXPECT_NE(pd_test::error_of([&] { pd::wardrobe_thumbnail(body, draper, draper.training_code(0), 4); }).find("size"),
            std::string::npos);
}
