// The whole single-image pipeline through the CLI: make-sample -> fit (tiny outfit
// schedule, untrained network) -> session folder -> retarget; session/PLY round trips.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/fit/fit_session.h"
#include "core/io/image_io.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "tests/temp_dir.h"

namespace fs = std::filesystem;
using namespace pd;

namespace {

std::string run(const std::string& args, int* rc) {
  std::string cmd = std::string(PD_TEST_BINARY) + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (fgets(buf.data(), buf.size(), p)) out += buf.data();
  *rc = pclose(p);
  return out;
}

std::string last_line(const std::string& s) {
  auto t = s;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  auto pos = t.rfind('\n');
  return pos == std::string::npos ? t : t.substr(pos + 1);
}

}  // namespace

TEST(FitSession, PlyRoundTrip) {
  const TempDir tmp("pd_fit_ply");
  const fs::path& dir = tmp.dir;
  std::vector<float> pts = {0.f, 1.f, 2.f, -1.5f, 0.25f, 3.f};
  write_points_ply((dir / "a.ply").string(), pts, {255, 0, 0, 0, 255, 0});
  EXPECT_EQ(read_points_ply((dir / "a.ply").string()), pts);
  write_points_ply((dir / "b.ply").string(), pts);
  EXPECT_EQ(read_points_ply((dir / "b.ply").string()), pts);
  std::ofstream(dir / "c.ply") << "ply\nformat ascii 1.0\nend_header\n";
  EXPECT_THROW(read_points_ply((dir / "c.ply").string()), Error);
}

TEST(FitSession, SampleFitSessionRetargetThroughTheCli) {
  const TempDir tmp("pd_fit_cli");
  const fs::path& dir = tmp.dir;
  std::string d = dir.string();
  int rc = 0;
  std::string out = run("make-sample --out " + d + "/sample --width 300 --height 400", &rc);
  ASSERT_EQ(rc, 0) << out;
  ImageU8 img = load_image(d + "/sample/sample.png");
  EXPECT_EQ(img.width, 300);
  Mask mask = load_cloth_mask(d + "/sample/sample_mask.png", {}, 300, 400);
  EXPECT_GT(mask.count(), 1000u);

  // A short outfit schedule keeps the test fast (the full one is `bench fit-outfit`).
  std::ofstream(d + "/tiny.json") << R"({"starts": 2, "coarse_iterations": 2, "refine_iterations": 2, "eval_every": 1})";
  out = run("fit --image " + d + "/sample/sample.png --mask " + d + "/sample/sample_mask.png --keypoints " + d +
                "/sample/sample_keypoints.json --outfit-config " + d + "/tiny.json --out " + d + "/session",
            &rc);
  ASSERT_EQ(rc, 0) << out;
  auto j = nlohmann::json::parse(last_line(out));
  EXPECT_LT(j.at("reproj_px").get<double>(), 8.0);
  EXPECT_GE(j.at("mask_iou").get<double>(), 0.0);
  EXPECT_GT(j.at("seconds").get<double>(), 0.0);
  for (const char* f : {"session.json", "outfit.ply", "overlay.png", "keypoints.json"})
    EXPECT_TRUE(fs::exists(d + "/session/" + f)) << f;

  FitSession s = load_session(d + "/session");
  EXPECT_EQ(s.image_width, 300);
  EXPECT_EQ(s.code.size(), 8u);
  EXPECT_EQ(s.points.size(), 8192u * 3);
  EXPECT_EQ(s.camera.width, 512);
  EXPECT_NEAR(s.reproj_px, j["reproj_px"].get<double>(), 1e-6);
  // The original-image camera projects like the crop camera mapped back.
  auto pc = s.camera.project({0.0, 0.0, 0.0});
  auto po = s.camera_original.project({0.0, 0.0, 0.0});
  auto back = s.crop.to_original(pc[0], pc[1]);
  EXPECT_NEAR(po[0], back[0], 1e-6);
  EXPECT_NEAR(po[1], back[1], 1e-6);

  out = run("retarget --session " + d + "/session --preset a-pose --betas 1,0.5 --out " + d + "/re.ply", &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_EQ(read_points_ply(d + "/re.ply").size(), 8192u * 3);
  out = run("retarget --session " + d + "/session --preset walk --out " + d + "/re.png", &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_EQ(load_image(d + "/re.png").width, 512);

  // Bad input: a mask of another size is a clear error, not a crash.
  ImageU8 small = mask_to_image(resize_mask(mask, 150, 200));
  save_image(d + "/small_mask.png", small);
  out = run("fit --image " + d + "/sample/sample.png --mask " + d + "/small_mask.png --keypoints " + d +
                "/sample/sample_keypoints.json --out " + d + "/bad",
            &rc);
  EXPECT_NE(rc, 0);
}
