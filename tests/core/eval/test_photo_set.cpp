// bench photo-set: the fit over a photo set, per photo and overall; a failing photo is reported,
// not fatal; a malformed photo_set.json is a clear error.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "core/eval/photo_set.h"
#include "core/io/image.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/temp_dir.h"

namespace {

void write_set(const std::filesystem::path& dir, const nlohmann::json& photos, int version = 1) {
  std::ofstream(dir / "photo_set.json") << nlohmann::json{{"format", "pointdrape-photo-set"}, {"version", version},
                                                          {"photos", photos}}
                                               .dump(1);
}

}  // namespace

TEST(PhotoSet, FitsEachPhotoAndReportsAFailingOneWithoutStopping) {
  TempDir t("pd_photo_set");
  const std::string s = pd::asset_path("samples");
  std::filesystem::copy_file(s + "/sample_keypoints.json", t.dir / "kp.json");
  // A person mask covering the whole photo: the body's silhouette against it is its share of the crop.
  const pd::ImageU8 photo = pd::load_image(s + "/sample.png");
  pd::Mask everything;
  everything.width = photo.width;
  everything.height = photo.height;
  everything.data.assign(size_t(photo.width) * photo.height, 1);
  pd::save_mask((t.dir / "all_person.png").string(), everything);
  write_set(t.dir, {{{"name", "sample"}, {"image", s + "/sample.png"}, {"keypoints", "kp.json"},
                     {"cloth_mask", s + "/sample_mask.png"}, {"view", "front"}},
                    {{"name", "body_only"}, {"image", s + "/sample.png"}, {"keypoints", "kp.json"},
                     {"person_mask", "all_person.png"}},
                    {{"name", "no_keypoints"}, {"image", s + "/sample.png"}, {"keypoints", "missing.json"}}});
  pd::PhotoSetOptions o;
  o.set_dir = t.dir.string();
  o.overlays = (t.dir / "overlays").string();
  o.person_masks = false;  // the body fits as without one; the mask is only scored against
  const nlohmann::json r = pd::bench_photo_set(o);
  ASSERT_EQ(r.at("per_photo").size(), 3u);
  EXPECT_EQ(r.at("failed"), 1);
  const auto& sample = r.at("per_photo")[0];
  // The bundled sample fits to mask IoU ~0.82 and ~2.5 px (docs/BENCHMARKS.md).
  EXPECT_GT(sample.at("mask_iou").get<double>(), 0.7);
  EXPECT_LT(sample.at("outside_mask").get<double>(), 0.3);
  EXPECT_GE(sample.at("outside_mask").get<double>(), 0.0);
  EXPECT_LT(sample.at("keypoint_error_crop_px").get<double>(), 8.0);
  EXPECT_EQ(sample.at("crop_px"), 512);
  EXPECT_TRUE(std::filesystem::exists(t.dir / "overlays" / "sample_overlay.png"));
  const auto& body = r.at("per_photo")[1];
  EXPECT_FALSE(body.contains("mask_iou"));
  EXPECT_LT(body.at("keypoint_error_crop_px").get<double>(), 8.0);
  // The body inside a mask of everything: IoU = its silhouette's share of the 512 px crop, well
  // above nothing and well below all (the sample's body is ~10-25% of its crop).
  EXPECT_FALSE(sample.contains("body_person_iou"));  // no person mask
  const double bp = body.at("body_person_iou").get<double>();
  EXPECT_GT(bp, 0.03);
  EXPECT_LT(bp, 0.5);
  EXPECT_DOUBLE_EQ(r.at("mean_body_person_iou").get<double>(), bp);
  EXPECT_EQ(body.at("body_outside_person").get<double>(), 0.0);  // nothing is outside everything
  const auto& failed = r.at("per_photo")[2];
  EXPECT_NE(failed.at("error").get<std::string>().find("missing.json"), std::string::npos) << failed.dump();
  EXPECT_EQ(r.at("photos_with_masks"), 1);
  EXPECT_DOUBLE_EQ(r.at("mean_mask_iou").get<double>(), sample.at("mask_iou").get<double>());
  EXPECT_EQ(r.at("worst_photo"), "sample");

  // --only runs the named photos; an unknown name is an error.
  o.only = "body_only";
  o.overlays.clear();
  EXPECT_EQ(pd::bench_photo_set(o).at("per_photo").size(), 1u);
  o.only = "nobody";
  EXPECT_THROW(pd::bench_photo_set(o), pd::Error);
}

TEST(PhotoSet, AMalformedSetFileIsAClearError) {
  TempDir t("pd_photo_set_bad");
  pd::PhotoSetOptions o;
  o.set_dir = t.dir.string();
  auto message = [&] {
    try {
      pd::bench_photo_set(o);
    } catch (const pd::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message().find("photo_set.json"), std::string::npos);  // missing
  write_set(t.dir, {{{"name", "a"}, {"image", "a.png"}, {"keypoints", "a.json"}}}, 2);
  EXPECT_NE(message().find("version"), std::string::npos);
  write_set(t.dir, {{{"name", "a"}, {"image", "a.png"}, {"keypoints", "a.json"}},
                    {{"name", "a"}, {"image", "b.png"}, {"keypoints", "b.json"}}});
  EXPECT_NE(message().find("appears twice"), std::string::npos);
  write_set(t.dir, {{{"name", "a"}, {"keypoints", "a.json"}}});
  EXPECT_NE(message().find("'image' missing"), std::string::npos);
  write_set(t.dir, nlohmann::json::array());
  EXPECT_NE(message().find("non-empty"), std::string::npos);
}
