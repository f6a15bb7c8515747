// Capture folders: loading, resizing (frames, masks, keypoints, truth camera), the split
// filter, max_frames, and the errors naming the bad file.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/appearance/capture.h"
#include "core/geom/camera.h"
#include "core/io/image.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/core/appearance/appearance_test_util.h"
#include "tests/temp_dir.h"

namespace {

namespace fs = std::filesystem;

constexpr int kW = 32, kH = 24;

pd::ImageU8 frame_image(int index, int W = kW, int H = kH) {
  pd::ImageU8 img;
  img.width = W;
  img.height = H;
  img.channels = 3;
  img.data.resize(size_t(W) * H * 3);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = uint8_t((x * 7 + y * 3 + c * 50 + index * 11) % 256);
  return img;
}

// A frame-sized mask (kW x kH) set on [x0,x1) x [y0,y1).
pd::Mask frame_rect(int x0, int y0, int x1, int y1) { return rect_mask(kW, kH, x0, y0, x1, y1); }

pd::Camera frame_camera(int index) {
  pd::Camera c = pd::Camera::front_view(kW, kH, 60.0, 3.0);
  c.t[0] = 0.01 * index;
  return c;
}

// A capture of `splits` (name, count) with masks, keypoints and truth.
struct TinyCapture {
  TempDir tmp;
  std::string dir;
  nlohmann::json info, truth;
  explicit TinyCapture(const std::vector<std::pair<std::string, int>>& splits) : tmp("pd_capture_test") {
    dir = tmp.dir.string();
    info = {{"version", 1}, {"kind", "pointdrape-capture"}, {"width", kW}, {"height", kH},
            {"body_model", "default"}, {"outfit_class", "skirt"}, {"seed", 3}, {"frames", nlohmann::json::array()}};
    truth = {{"version", 1}, {"betas", std::vector<float>{0.5f, -0.2f, 0, 0, 0, 0, 0, 0, 0, 0.1f}},
             {"frames", nlohmann::json::object()}};
    int index = 0;
    for (const auto& [split, count] : splits)
      for (int i = 0; i < count; ++i, ++index) {
        char name[64];
        std::snprintf(name, sizeof name, "%s/%04d", split.c_str(), i);
        info["frames"].push_back({{"name", name}, {"split", split}});
        const std::string base = dir + "/" + name;
        pd::save_image(base + ".png", frame_image(index));
        pd::save_mask(base + "_cloth.png", frame_rect(10, 8, 22, 16));
        pd::save_mask(base + "_person.png", frame_rect(8, 2, 24, 22));
        pd::PersonKeypoints kp;
        kp.points[1] = {16.0f + index, 4.0f, 0.9f};
        pd::write_openpose(base + "_keypoints.json", {kp});
        std::vector<float> pose(72, 0.0f);
        pose[0] = 0.1f * index;
        truth["frames"][name] = {{"pose", pose}, {"trans", {0.0, 0.1 * index, 0.0}},
                                 {"camera", pd::camera_to_json(frame_camera(index))}};
      }
    write();
  }
  void write() const {
    pd::write_file_atomic(dir + "/capture.json", info.dump(1));
    pd::write_file_atomic(dir + "/truth.json", truth.dump(1));
  }
  std::string path(const std::string& rel) const { return dir + "/" + rel; }
};

TEST(Capture, LoadsFramesMasksKeypointsAndTruth) {
  TinyCapture cap({{"train", 3}, {"heldout_camera", 2}});
  pd::Capture c = pd::load_capture(cap.dir);
  EXPECT_EQ(c.width, kW);
  EXPECT_EQ(c.height, kH);
  EXPECT_EQ(c.info.value("outfit_class", ""), "skirt");
  ASSERT_EQ(c.frames.size(), 5u);
  EXPECT_EQ(c.frames[0].name, "train/0000");
  EXPECT_EQ(c.frames[4].name, "heldout_camera/0001");
  EXPECT_EQ(c.frames[4].split, "heldout_camera");
  ASSERT_EQ(c.betas.size(), 10u);
  EXPECT_FLOAT_EQ(c.betas[1], -0.2f);
  for (int i = 0; i < 5; ++i) {
    const pd::CaptureFrame& f = c.frames[i];
    EXPECT_EQ(f.rgb.data, frame_image(i).data) << f.name;
    EXPECT_EQ(f.cloth.data, frame_rect(10, 8, 22, 16).data);
    EXPECT_EQ(f.person.data, frame_rect(8, 2, 24, 22).data);
    ASSERT_TRUE(f.has_keypoints);
    EXPECT_FLOAT_EQ(f.keypoints.points[1].x, 16.0f + i);
    ASSERT_TRUE(f.has_truth);
    EXPECT_FLOAT_EQ(f.body.pose[0], 0.1f * i);
    EXPECT_FLOAT_EQ(f.body.trans[1], 0.1f * i);
    EXPECT_FLOAT_EQ(f.body.betas[0], 0.5f);
    EXPECT_DOUBLE_EQ(f.camera.t[0], frame_camera(i).t[0]);
    EXPECT_EQ(f.camera.width, kW);
  }
  EXPECT_EQ(c.split("train").size(), 3u);
  EXPECT_EQ(c.split("heldout_camera")[1]->name, "heldout_camera/0001");
  EXPECT_TRUE(c.split("slow").empty());

  // Without truth, and without keypoint files.
  pd::CaptureLoadOptions o;
  o.truth = false;
  fs::remove(cap.path("train/0001_keypoints.json"));
  pd::Capture n = pd::load_capture(cap.dir, o);
  EXPECT_TRUE(n.betas.empty());
  EXPECT_FALSE(n.frames[0].has_truth);
  EXPECT_FALSE(n.frames[1].has_keypoints);
  EXPECT_TRUE(n.frames[2].has_keypoints);
}

TEST(Capture, SplitFilterAndMaxFrames) {
  TinyCapture cap({{"train", 6}, {"heldout_camera", 2}, {"slow", 3}});
  pd::CaptureLoadOptions o;
  o.splits = {"slow", "heldout_camera"};
  pd::Capture c = pd::load_capture(cap.dir, o);
  ASSERT_EQ(c.frames.size(), 5u);
  for (const auto& f : c.frames) EXPECT_NE(f.split, "train");
  o.splits = {"train"};
  o.max_frames = 3;  // evenly spaced: 0, 2, 4 of 6
  c = pd::load_capture(cap.dir, o);
  ASSERT_EQ(c.frames.size(), 3u);
  EXPECT_EQ(c.frames[0].name, "train/0000");
  EXPECT_EQ(c.frames[1].name, "train/0002");
  EXPECT_EQ(c.frames[2].name, "train/0004");
  o.splits.clear();
  o.max_frames = 2;  // per split
  c = pd::load_capture(cap.dir, o);
  EXPECT_EQ(c.split("train").size(), 2u);
  EXPECT_EQ(c.split("heldout_camera").size(), 2u);
  EXPECT_EQ(c.split("slow").size(), 2u);
}

TEST(Capture, ResizesFramesMasksKeypointsAndCamera) {
  TinyCapture cap({{"train", 2}});
  pd::CaptureLoadOptions o;
  o.width = 16;
  pd::Capture c = pd::load_capture(cap.dir, o);
  EXPECT_EQ(c.width, 16);
  EXPECT_EQ(c.height, 12);  // the aspect kept
  const pd::CaptureFrame& f = c.frames[1];
  EXPECT_EQ(f.rgb.width, 16);
  EXPECT_EQ(f.rgb.height, 12);
  EXPECT_EQ(f.rgb.channels, 3);
  // Area resampling: an output pixel is the mean of its 2x2 source block.
  const pd::ImageU8 src = frame_image(1);
  const int mean = (src.at(6, 4, 0) + src.at(7, 4, 0) + src.at(6, 5, 0) + src.at(7, 5, 0) + 2) / 4;
  EXPECT_NEAR(f.rgb.at(3, 2, 0), mean, 1);
  // Masks: the rectangles at half size.
  EXPECT_EQ(f.person.data, rect_mask(16, 12, 4, 1, 12, 11).data);
  EXPECT_EQ(f.cloth.data, rect_mask(16, 12, 5, 4, 11, 8).data);
  // Keypoints and camera in the resized pixels: u' = u/2 - 1/4 (pixel centres at integers).
  EXPECT_FLOAT_EQ(f.keypoints.points[1].x, 17.0f / 2 - 0.25f);
  const pd::Camera orig = frame_camera(1);
  EXPECT_EQ(f.camera.width, 16);
  EXPECT_EQ(f.camera.height, 12);
  for (const std::array<double, 3> X : {std::array<double, 3>{0.1, 0.2, 0.05}, std::array<double, 3>{-0.3, -0.1, 0.0}}) {
    const auto p = orig.project(X), q = f.camera.project(X);
    EXPECT_NEAR(q[0], p[0] / 2 - 0.25, 1e-9);
    EXPECT_NEAR(q[1], p[1] / 2 - 0.25, 1e-9);
  }
}

TEST(Capture, BadFoldersAreErrorsNamingTheFile) {
  {
    TempDir empty("pd_capture_empty");
    expect_error([&] { pd::load_capture(empty.dir.string()); }, {"capture.json"});
  }
  auto with_capture = [](const std::function<void(TinyCapture&)>& spoil, const std::vector<std::string>& parts) {
    TinyCapture cap({{"train", 2}, {"heldout_pose", 1}});
    spoil(cap);
    expect_error([&] { pd::load_capture(cap.dir); }, parts);
  };
  with_capture([](TinyCapture& c) { c.info["version"] = 2; c.write(); }, {"capture.json", "version"});
  with_capture([](TinyCapture& c) { c.info["kind"] = "pointdrape-fit-session"; c.write(); }, {"capture.json", "kind"});
  with_capture([](TinyCapture& c) { c.info["frames"][0]["name"] = "../outside"; c.write(); }, {"capture.json", "frames[0]"});
  with_capture([](TinyCapture& c) { fs::remove(c.path("train/0001.png")); }, {"train/0001.png", "missing"});
  with_capture([](TinyCapture& c) { fs::remove(c.path("train/0000_person.png")); }, {"train/0000_person.png", "missing"});
  with_capture([](TinyCapture& c) { fs::remove(c.path("heldout_pose/0000_cloth.png")); },
               {"heldout_pose/0000_cloth.png", "missing"});
  with_capture([](TinyCapture& c) { pd::save_image(c.path("train/0001.png"), frame_image(1, kW - 2, kH)); },
               {"train/0001.png", "30x24"});
  with_capture([](TinyCapture& c) { pd::save_mask(c.path("train/0001_cloth.png"), rect_mask(kW, kH + 1, 0, 0, 4, 4)); },
               {"train/0001_cloth.png", "32x25"});
  with_capture([](TinyCapture& c) { pd::save_mask(c.path("train/0001_person.png"), frame_rect(0, 0, 0, 0)); },
               {"train/0001_person.png", "covers nothing"});
  with_capture([](TinyCapture& c) { c.truth["frames"]["train/0001"]["pose"] = std::vector<float>(71, 0.0f); c.write(); },
               {"truth.json", "train/0001", "pose"});
  with_capture([](TinyCapture& c) { c.truth["frames"]["train/0000"]["camera"].erase("fx"); c.write(); },
               {"truth.json", "train/0000", "camera"});
  with_capture([](TinyCapture& c) { c.truth["frames"].erase("heldout_pose/0000"); c.write(); },
               {"truth.json", "heldout_pose/0000", "missing"});
  with_capture([](TinyCapture& c) { c.truth["frames"]["train/9999"] = c.truth["frames"]["train/0000"]; c.write(); },
               {"truth.json", "train/9999"});
  with_capture([](TinyCapture& c) { c.truth["betas"] = {1, 2, 3}; c.write(); }, {"truth.json", "betas"});
  with_capture([](TinyCapture& c) { pd::write_file_atomic(c.path("truth.json"), "{not json"); }, {"truth.json"});

  // Malformed truth is not read when truth is off.
  TinyCapture cap({{"train", 1}});
  pd::write_file_atomic(cap.path("truth.json"), "{not json");
  pd::CaptureLoadOptions o;
  o.truth = false;
  EXPECT_EQ(pd::load_capture(cap.dir, o).frames.size(), 1u);
}

}  // namespace
