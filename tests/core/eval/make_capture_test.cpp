// make-capture: the synthetic capture folder (core/eval/make_capture.h) - deterministic per
// seed, masks consistent, the truth reprojects the keypoints, capture.json complete.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "core/body/body.h"
#include "core/eval/make_capture.h"
#include "core/fit/body_fit.h"
#include "core/garment/templates.h"
#include "core/geom/camera.h"
#include "core/io/image.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/core/eval/capture_test_data.h"
#include "tests/temp_dir.h"

namespace fs = std::filesystem;
using namespace pd;

namespace {

MakeCaptureOptions tiny(const std::string& out, const std::string& config, uint64_t seed) {
  return pd_test::small_capture(out, "dress", seed, 3, 96, 2, config);
}

// Every file of the folder, by relative path, with its bytes.
std::map<std::string, std::string> folder_bytes(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = read_file(e.path().string());
  return out;
}

// One capture shared by the tests of this file (made once per process).
struct Shared {
  TempDir tmp{"pd_make_capture"};
  std::string config = pd_test::fast_garment_config(tmp.dir.string());
  std::string a = (tmp.dir / "a").string();
  nlohmann::json info = make_capture(tiny(a, config, 5));
};
Shared& shared() {
  static Shared s;
  return s;
}

}  // namespace

TEST(MakeCapture, SameSeedSameBytesOtherSeedDiffers) {
  Shared& s = shared();
  const std::string again = (s.tmp.dir / "again").string(), other = (s.tmp.dir / "other").string();
  make_capture(tiny(again, s.config, 5));
  make_capture(tiny(other, s.config, 6));
  const auto A = folder_bytes(s.a), B = folder_bytes(again), C = folder_bytes(other);
  ASSERT_EQ(A.size(), B.size());
  for (const auto& [name, bytes] : A) {
    ASSERT_TRUE(B.count(name)) << name;
    EXPECT_TRUE(bytes == B.at(name)) << name << " differs between two runs of the same seed";
  }
  ASSERT_TRUE(C.count("train/0000.png"));
  EXPECT_NE(A.at("train/0000.png"), C.at("train/0000.png"));
  EXPECT_NE(A.at("truth.json"), C.at("truth.json"));
}

TEST(MakeCapture, CaptureJsonListsEveryFrameAndItsFiles) {
  Shared& s = shared();
  const nlohmann::json info = nlohmann::json::parse(read_file(s.a + "/capture.json"));
  EXPECT_EQ(info, s.info);
  EXPECT_EQ(info["version"], 1);
  EXPECT_EQ(info["kind"], "pointdrape-capture");
  EXPECT_EQ(info["width"], 96);
  EXPECT_EQ(info["height"], 96);
  EXPECT_EQ(info["outfit_class"], "dress");
  EXPECT_EQ(info["seed"], 5);
  std::map<std::string, int> per_split;
  std::set<std::string> names;
  for (const auto& f : info["frames"]) {
    const std::string name = f["name"], split = f["split"];
    EXPECT_EQ(name.substr(0, split.size() + 1), split + "/") << name;
    names.insert(name);
    ++per_split[split];
    for (const char* suffix : {".png", "_cloth.png", "_person.png", "_keypoints.json"})
      EXPECT_TRUE(fs::exists(s.a + "/" + name + suffix)) << name << suffix;
  }
  EXPECT_EQ(names.size(), info["frames"].size());
  EXPECT_EQ(per_split["train"], 3);
  EXPECT_EQ(per_split["heldout_camera"], 1);
  EXPECT_EQ(per_split["heldout_pose"], 2);
  EXPECT_EQ(per_split["slow"], 2);
  EXPECT_TRUE(names.count("train/0000") && names.count("slow/0001"));
  // truth.json: one entry per frame, the betas.
  const nlohmann::json truth = nlohmann::json::parse(read_file(s.a + "/truth.json"));
  EXPECT_EQ(truth["version"], 1);
  EXPECT_EQ(truth["betas"].size(), 10u);
  EXPECT_EQ(truth["frames"].size(), names.size());
  for (const auto& n : names) {
    ASSERT_TRUE(truth["frames"].contains(n)) << n;
    EXPECT_EQ(truth["frames"][n]["pose"].size(), 72u);
    EXPECT_EQ(truth["frames"][n]["trans"].size(), 3u);
  }
}

TEST(MakeCapture, MasksNonEmptyClothInsidePersonAndImageNotFlat) {
  Shared& s = shared();
  for (const auto& f : s.info["frames"]) {
    const std::string base = s.a + "/" + f["name"].get<std::string>();
    const Mask cloth = load_cloth_mask(base + "_cloth.png"), person = load_cloth_mask(base + "_person.png");
    const ImageU8 rgb = load_image(base + ".png");
    ASSERT_EQ(rgb.width, 96);
    ASSERT_EQ(rgb.height, 96);
    ASSERT_EQ(cloth.width, 96);
    ASSERT_EQ(person.width, 96);
    EXPECT_GT(cloth.count(), 30u) << base;
    EXPECT_GT(person.count(), cloth.count()) << base;  // the head, arms, feet are not cloth
    EXPECT_LT(person.count(), size_t(96 * 96 / 2)) << base;
    size_t outside = 0;
    for (size_t i = 0; i < cloth.data.size(); ++i) outside += cloth.data[i] && !person.data[i];
    EXPECT_EQ(outside, 0u) << base;
    // Person pixels differ from the backdrop on average.
    double in = 0, out = 0;
    for (size_t i = 0; i < person.data.size(); ++i) {
      const double g = rgb.data[3 * i] + rgb.data[3 * i + 1] + rgb.data[3 * i + 2];
      (person.data[i] ? in : out) += g;
    }
    in /= person.count();
    out /= person.data.size() - person.count();
    EXPECT_GT(std::abs(in - out), 15.0) << base;
  }
}

TEST(MakeCapture, TruthReprojectsTheKeypoints) {
  Shared& s = shared();
  Body body(default_body_path());
  const nlohmann::json truth = nlohmann::json::parse(read_file(s.a + "/truth.json"));
  std::set<std::string> cameras;
  for (const auto& f : s.info["frames"]) {
    const std::string name = f["name"];
    const nlohmann::json& t = truth["frames"][name];
    BodyParams p;
    for (int i = 0; i < 72; ++i) p.pose[i] = t["pose"][i];
    for (int i = 0; i < 10; ++i) p.betas[i] = truth["betas"][i];
    for (int i = 0; i < 3; ++i) p.trans[i] = t["trans"][i];
    const Camera cam = camera_from_json(t["camera"], name);
    cameras.insert(t["camera"].dump());
    EXPECT_EQ(cam.width, 96);
    const auto proj = project_body_keypoints(body, p, cam);
    const PersonKeypoints kp = read_openpose(s.a + "/" + name + "_keypoints.json");
    double sq = 0;
    int n = 0;
    for (int k = 0; k < kBody25Count; ++k) {
      if (!(kp.points[k].confidence > 0)) continue;
      const double dx = kp.points[k].x - proj[k][0], dy = kp.points[k].y - proj[k][1];
      EXPECT_LT(std::sqrt(dx * dx + dy * dy), 5.0) << name << " keypoint " << k;  // 1 px noise, 5 sigma
      sq += dx * dx + dy * dy;
      ++n;
    }
    EXPECT_GE(n, 20) << name;
    EXPECT_LT(std::sqrt(sq / n), 2.5) << name;
  }
  EXPECT_EQ(cameras.size(), 2u);  // the training camera and the held-out one
  // The turn: train frame 1 of 3 is the body turned by 120 degrees about +Y.
  EXPECT_NEAR(truth["frames"]["train/0001"]["pose"][1].get<double>(), 2 * M_PI / 3, 1e-5);
  EXPECT_NEAR(truth["frames"]["train/0001"]["pose"][0].get<double>(), 0.0, 1e-6);
}

TEST(MakeCapture, BadOptionsAreErrors) {
  TempDir tmp("pd_make_capture_bad");
  const std::string out = (tmp.dir / "bad").string();
  struct { std::string config; } s{""};  // every case fails before the generator loads
  auto expect_error = [&](MakeCaptureOptions o, const char* what) {
    EXPECT_THROW(make_capture(o), Error) << what;
  };
  MakeCaptureOptions o = tiny(out, s.config, 1);
  o.size = 48;
  expect_error(o, "size < 64");
  o = tiny(out, s.config, 1);
  o.frames = 0;
  expect_error(o, "no training frames");
  o = tiny(out, s.config, 1);
  o.outfit = -1;
  expect_error(o, "neither --outfit nor --random");
  o.random = true;
  o.outfit = 2;
  expect_error(o, "both --outfit and --random");
  o = tiny(out, s.config, 1);
  o.outfit_class = "cape";
  expect_error(o, "unknown class");
  o = tiny(out, s.config, 1);
  o.heldout_pose = -1;
  expect_error(o, "negative split size");
  o = tiny("", s.config, 1);
  expect_error(o, "no --out");
  EXPECT_FALSE(fs::exists(out + "/capture.json"));
}
