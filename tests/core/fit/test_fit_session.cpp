// The whole single-image pipeline through the CLI: make-sample -> fit (tiny outfit
// schedule) -> session folder -> retarget; a fit from in-memory inputs; the session round trip.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/fit/fit_session.h"
#include "core/io/keypoints.h"
#include "core/io/ply.h"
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

// The GUI's path: the image, mask and keypoints handed over in memory (the request names no
// file) fit exactly as the same inputs read from their files; the session records where each
// came from and saves the edited ones, so it reopens with them.
TEST(FitSession, InMemoryInputsFitAsTheirFilesAndAreSavedWithTheSession) {
  const TempDir tmp("pd_fit_memory");
  const std::string d = tmp.dir.string();
  int rc = 0;
  std::string out = run("make-sample --out " + d + "/sample --width 300 --height 400", &rc);
  ASSERT_EQ(rc, 0) << out;
  std::ofstream(d + "/tiny.json") << R"({"starts": 2, "coarse_iterations": 2, "refine_iterations": 2, "eval_every": 1})";
  FitRequest files;
  files.image = d + "/sample/sample.png";
  files.mask = d + "/sample/sample_mask.png";
  files.keypoints = d + "/sample/sample_keypoints.json";
  files.outfit_config = d + "/tiny.json";
  const FitSession from_files = run_fit(files);

  FitRequest options = files;
  options.image = options.mask = options.keypoints = "";
  FitInputs memory;
  memory.image = load_image(files.image);
  memory.image_source.path = files.image;
  memory.mask = load_cloth_mask(files.mask, {}, memory.image.width, memory.image.height);
  memory.mask_source.edited = true;
  memory.keypoints = read_openpose(files.keypoints);
  memory.keypoints_source.edited = true;
  const FitSession from_memory = run_fit(options, memory);
  EXPECT_EQ(from_memory.body.pose, from_files.body.pose);
  EXPECT_EQ(from_memory.body.betas, from_files.body.betas);
  EXPECT_EQ(from_memory.body.trans, from_files.body.trans);
  EXPECT_EQ(from_memory.camera.t, from_files.camera.t);
  EXPECT_EQ(from_memory.code, from_files.code);
  EXPECT_EQ(from_memory.points, from_files.points);
  EXPECT_EQ(from_memory.mask_iou, from_files.mask_iou);
  EXPECT_EQ(from_memory.reproj_px, from_files.reproj_px);
  EXPECT_EQ(from_memory.overlay.data, from_files.overlay.data);

  // Files: their absolute paths are the sources. Edited: saved once, into the session folder.
  save_session(d + "/files", from_files);
  save_session(d + "/memory", from_memory);
  auto doc = nlohmann::json::parse(std::ifstream(d + "/memory/session.json"));
  EXPECT_EQ(doc["inputs"]["sources"]["mask"], kEditedInApp);
  EXPECT_EQ(doc["inputs"]["sources"]["keypoints"], kEditedInApp);
  EXPECT_EQ(doc["inputs"]["sources"]["image"], fs::absolute(files.image).lexically_normal().string());
  EXPECT_EQ(doc["inputs"]["mask"], kSessionEditedMask);
  const FitSession reopened = load_session(d + "/memory");
  EXPECT_TRUE(reopened.mask_source.edited);
  EXPECT_TRUE(reopened.keypoints_source.edited);
  EXPECT_EQ(fs::path(reopened.inputs.mask), fs::absolute(d + "/memory/" + kSessionEditedMask).lexically_normal());
  EXPECT_EQ(load_cloth_mask(reopened.inputs.mask, reopened.inputs.mask_options).data, memory.mask.data);
  EXPECT_EQ(reopened.edited_mask.data, memory.mask.data);
  for (int k = 0; k < kBody25Count; ++k) EXPECT_EQ(reopened.edited_keypoints.points[k].x, memory.keypoints.points[k].x) << k;
  EXPECT_EQ(reopened.points, from_memory.points);

  const FitSession by_file = load_session(d + "/files");
  EXPECT_FALSE(by_file.mask_source.edited);
  EXPECT_EQ(by_file.mask_source.path, fs::absolute(files.mask).lexically_normal().string());
  EXPECT_FALSE(fs::exists(d + "/files/" + kSessionEditedMask));

  // A session folder from before "sources": every input was its file.
  doc = nlohmann::json::parse(std::ifstream(d + "/files/session.json"));
  doc["inputs"].erase("sources");
  std::ofstream(d + "/files/session.json") << doc.dump(1);
  const FitSession old = load_session(d + "/files");
  EXPECT_FALSE(old.keypoints_source.edited);
  EXPECT_EQ(old.keypoints_source.path, old.inputs.keypoints);
  EXPECT_EQ(old.inputs.mask, by_file.inputs.mask);
  EXPECT_EQ(old.code, from_files.code);
}
