// Body tracking through a video (core/fit/video_fit.h) and eval-video (core/eval/eval_video.h) on
// a small synthetic capture laid out as a user's video: the tracked motion is smoother than
// per-frame fits, one shape, skipped frames, mask propagation, a video file, the session's video.json.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/eval/eval_video.h"
#include "core/eval/make_capture.h"
#include "core/fit/fit_session.h"
#include "core/fit/video_fit.h"
#include "core/garment/templates.h"
#include "core/io/image.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"
#include "tests/core/eval/capture_test_data.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using namespace pd;
using pd_test::error_of;

namespace {

// A capture of 36 turn frames (10 degrees a frame) at 160 px (fast cloth schedule), made once per test process.
const std::string& capture_dir() {
  static const std::string dir = [] {
    const std::string d = process_temp_dir("video_fit_capture");
    const MakeCaptureOptions o =
        pd_test::small_capture(d + "/capture", "skirt", 11, 36, 160, 1, pd_test::fast_garment_config(d));
    make_capture(o);
    return o.out;
  }();
  return dir;
}

VideoFitRequest request_for(const std::string& video_dir) {
  VideoFitRequest r;
  r.video = video_dir + "/frames";
  r.masks = video_dir + "/masks";
  r.keypoints = video_dir + "/keypoints";
  return r;
}

}  // namespace

TEST(VideoFit, CameraTranslationMovesWithTheCrop) {
  // A body point seen through crop A's camera lands at the same original pixel through crop B's
  // camera with the converted translation (weak perspective: within a pixel for a long lens).
  Camera cam = Camera::front_view(512, 512);
  cam.t = {0.05, 0.2, 20.0};
  CropTransform a{0.8, 30, -12, 512}, b{1.1, -40, 25, 512};
  Camera cb = cam;
  cb.t = camera_t_for_crop(cam.t, a, b, cam);
  for (const auto& X : std::vector<std::array<double, 3>>{{0.0, 0.0, 0.0}, {0.3, 0.5, 0.1}, {-0.2, -0.8, -0.1}}) {
    const auto pa = cam.project(X), pb = cb.project(X);
    const auto oa = a.to_original(pa[0], pa[1]), ob = b.to_original(pb[0], pb[1]);
    // Exact for points at the body's depth; off by their depth's share (0.1 m of 20 m) of the
    // distance from the principal point otherwise: a start for the optimiser, not a fit.
    EXPECT_NEAR(oa[0], ob[0], 2.0);
    EXPECT_NEAR(oa[1], ob[1], 2.0);
  }
}

TEST(VideoFit, TrackingIsSmootherThanPerFrameFitsWithOneShape) {
  TempDir t("video_fit_track");
  EvalVideoOptions o;
  o.captures = {capture_dir()};
  o.work_dir = t.dir.string();
  o.baseline = true;
  o.outfit_config = pd_test::fast_outfit_config(t.dir.string());
  const nlohmann::json r = eval_video(o);
  const auto& c = r["captures"][0];
  EXPECT_EQ(c["fitted"].get<int>(), 36);
  // The tracked motion follows the true one more closely than frames fitted one by one, and the
  // pose is at least as good.
  const double jitter = c["jitter_mm"].get<double>(), base_jitter = c["baseline_jitter_mm"].get<double>();
  const double joint = c["joint_error_mm"].get<double>(), base_joint = c["baseline_joint_error_mm"].get<double>();
  EXPECT_LT(jitter, base_jitter) << c.dump();
  EXPECT_LT(jitter, 0.6 * c["true_motion_mm"].get<double>()) << c.dump();
  EXPECT_LT(joint, base_joint * 1.25) << c.dump();
  EXPECT_LT(joint, 80.0) << c.dump();
  ASSERT_TRUE(c["code_chamfer_m2"].is_number()) << c.dump();
  EXPECT_LT(c["code_chamfer_m2"].get<double>(), 5e-3);
  // The session holds every frame's fit, one shape for all, and loads back.
  const FitSession s = load_session(o.work_dir + "/capture_session");
  ASSERT_FALSE(s.video.is_null());
  const VideoFit v = video_fit_from_json(s.video, "video.json");
  ASSERT_EQ(v.frames.size(), 36u);
  for (const auto& f : v.frames) {
    ASSERT_TRUE(f.fitted) << f.skipped;
    EXPECT_EQ(f.body.betas, v.betas);
    EXPECT_LT(f.reproj_px, 6.0) << f.name;
  }
  EXPECT_EQ(s.body.betas, v.betas);
  EXPECT_EQ(s.code, v.code);
  EXPECT_EQ(v.code_frames.size(), 6u);
  // The JSON round trip is exact.
  EXPECT_EQ(video_fit_to_json(video_fit_from_json(video_fit_to_json(v), "x")), video_fit_to_json(v));
}

TEST(VideoFit, FramesWithoutKeypointsOrMasksAreSkippedUnlessTooFewRemain) {
  TempDir t("video_fit_skip");
  const std::string vd = t.dir.string() + "/video";
  write_capture_as_video(capture_dir(), vd, 2, 8);  // 8 frames: 0, 2, ..., 14 of the turn (numbers 0..14)
  fs::remove(vd + "/keypoints/video_000000000004_keypoints.json");
  fs::remove(vd + "/masks/000006_cloth.png");
  VideoFitRequest r = request_for(vd);
  r.outfit_config = pd_test::fast_outfit_config(t.dir.string());
  const FitSession s = run_video_fit(r);
  const VideoFit v = video_fit_from_json(s.video, "video.json");
  ASSERT_EQ(v.frames.size(), 8u);
  EXPECT_EQ(v.fitted_count(), 6);
  EXPECT_NE(v.frames[2].skipped.find("no keypoint file for frame number 4"), std::string::npos) << v.frames[2].skipped;
  EXPECT_NE(v.frames[3].skipped.find("no cloth mask for frame number 6"), std::string::npos) << v.frames[3].skipped;
  // A frame range and stride pick positions of the sequence.
  r.range = parse_frame_range("1:5:2", "--frames");
  r.fit_outfit = false;
  const VideoFit v2 = video_fit_from_json(run_video_fit(r).video, "video.json");
  ASSERT_EQ(v2.frames.size(), 3u);
  EXPECT_EQ(v2.frames[0].number, 2);
  EXPECT_EQ(v2.frames[2].number, 10);
  // Too few left is an error that says why.
  for (int n : {0, 2, 8, 10, 12}) {
    char name[64];
    std::snprintf(name, sizeof name, "/keypoints/video_%012d_keypoints.json", n);
    fs::remove(vd + name);
  }
  r.range = FrameRange{};
  EXPECT_NE(error_of([&] { run_video_fit(r); }).find("only 2 of 8 frames"), std::string::npos);  // body only: 6, 14
  r.fit_outfit = true;
  EXPECT_NE(error_of([&] { run_video_fit(r); }).find("only 1 of 8 frames"), std::string::npos);  // 6 has no mask
}

TEST(VideoFit, MasksPropagateFromKeyFrames) {
  TempDir t("video_fit_propagate");
  const std::string vd = t.dir.string() + "/video";
  write_capture_as_video(capture_dir(), vd, 1, 6);
  // Propagation alone: each frame's mask from its neighbour against the true mask.
  double worst = 1.0;
  for (int i = 1; i < 6; ++i) {
    char a[32], b[32];
    std::snprintf(a, sizeof a, "%06d", i - 1);
    std::snprintf(b, sizeof b, "%06d", i);
    const Mask from = load_cloth_mask(vd + "/masks/" + a + "_cloth.png");
    const Mask truth = load_cloth_mask(vd + "/masks/" + b + "_cloth.png");
    const PersonKeypoints ka = read_openpose(vd + "/keypoints/video_000000" + a + "_keypoints.json");
    const PersonKeypoints kb = read_openpose(vd + "/keypoints/video_000000" + b + "_keypoints.json");
    const Mask m = propagate_cloth_mask(from, ka, kb, load_image(vd + "/frames/" + b + ".png"));
    worst = std::min(worst, mask_iou(m, truth));
  }
  EXPECT_GT(worst, 0.7);
  // The fit with masks on frames 0 and 5 only: the others propagated, every frame fitted.
  for (int i = 1; i < 5; ++i) {
    char m[32];
    std::snprintf(m, sizeof m, "/masks/%06d_cloth.png", i);
    fs::remove(vd + m);
  }
  VideoFitRequest r = request_for(vd);
  r.outfit_config = pd_test::fast_outfit_config(t.dir.string());
  EXPECT_NE(error_of([&] { run_video_fit(r); }).find("only 2 of 6"), std::string::npos);
  r.propagate_masks = true;
  const VideoFit v = video_fit_from_json(run_video_fit(r).video, "video.json");
  EXPECT_EQ(v.fitted_count(), 6);
  int propagated = 0;
  for (const auto& f : v.frames) propagated += f.mask_propagated;
  EXPECT_EQ(propagated, 4);
  EXPECT_GT(v.code_mask_iou, 0.5);
}

TEST(VideoFit, ReadsAVideoFile) {
  TempDir t("video_fit_file");
  const std::string vd = t.dir.string() + "/video";
  const int n = write_capture_as_video(capture_dir(), vd, 1, 5);
  const std::string video = t.dir.string() + "/turn.avi";
  {
    cv::VideoWriter w(video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cv::Size(160, 160));
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < n; ++i) {
      char f[32];
      std::snprintf(f, sizeof f, "/frames/%06d.png", i);
      const ImageU8 img = load_image(vd + f);
      cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<uint8_t*>(img.data.data())), bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      w.write(bgr);
    }
  }
  VideoFitRequest r = request_for(vd);
  r.video = video;
  r.fit_outfit = false;
  const FitSession s = run_video_fit(r);
  const VideoFit v = video_fit_from_json(s.video, "video.json");
  EXPECT_EQ(v.fitted_count(), 5);
  EXPECT_EQ(v.image_width, 160);
  EXPECT_EQ(s.inputs.image, fs::absolute(video).lexically_normal().string());
  EXPECT_EQ(v.frames[3].name, "frame 3");
}

TEST(VideoFit, MalformedVideoJsonIsAnErrorNamingTheField) {
  VideoFit v;
  v.video = "/x.mp4";
  v.image_width = v.image_height = 64;
  v.crop_size = 512;
  VideoFrameFit f;
  f.fitted = false;
  f.skipped = "no keypoints";
  v.frames.push_back(f);
  nlohmann::json j = video_fit_to_json(v);
  EXPECT_EQ(video_fit_from_json(j, "v.json").frames.size(), 1u);
  nlohmann::json bad = j;
  bad["version"] = 7;
  EXPECT_NE(error_of([&] { video_fit_from_json(bad, "v.json"); }).find("version"), std::string::npos);
  bad = j;
  bad["betas"][0] = 1e9;
  EXPECT_NE(error_of([&] { video_fit_from_json(bad, "v.json"); }).find("betas"), std::string::npos);
  bad = j;
  bad["reference"] = 5;
  EXPECT_NE(error_of([&] { video_fit_from_json(bad, "v.json"); }).find("reference"), std::string::npos);
  bad = j;
  bad["frames"][0].erase("name");
  EXPECT_NE(error_of([&] { video_fit_from_json(bad, "v.json"); }).find("frames[0]"), std::string::npos);
}
