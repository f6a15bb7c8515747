// Frame sequences (core/io/image_sequence.h): video files and image folders read frame by frame,
// frame ranges, masks and OpenPose files matched by frame number.
#ifdef PD_TEST_HAVE_IMAGE
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <opencv2/videoio.hpp>

#include "core/io/image.h"
#include "core/io/image_sequence.h"
#include "core/io/keypoints.h"
#include "core/util/error.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using namespace pd;
using pd_test::error_of;

namespace {

ImageU8 solid(int w, int h, uint8_t r) {
  ImageU8 img;
  img.width = w;
  img.height = h;
  img.channels = 3;
  img.data.assign(size_t(w) * h * 3, 0);
  for (size_t i = 0; i < img.data.size(); i += 3) img.data[i] = r;
  return img;
}

PersonKeypoints person_at(float x) {
  PersonKeypoints p;
  for (int k = 0; k < kBody25Count; ++k) p.points[size_t(k)] = {x + float(k % 5), 10.0f + float(k), 0.9f};
  return p;
}

}  // namespace

TEST(FrameRange, ParsesAndRefuses) {
  FrameRange r = parse_frame_range("3:10:2", "--frames");
  EXPECT_EQ(r.first, 3);
  EXPECT_EQ(r.last, 10);
  EXPECT_EQ(r.stride, 2);
  r = parse_frame_range("5:", "--frames");
  EXPECT_EQ(r.first, 5);
  EXPECT_EQ(r.last, -1);
  EXPECT_EQ(r.stride, 1);
  r = parse_frame_range(":4", "--frames");
  EXPECT_EQ(r.first, 0);
  EXPECT_EQ(r.last, 4);
  for (const char* bad : {"7", "a:b", "1:2:0", "9:3", "-1:4", "1:2:x"})
    EXPECT_NE(error_of([&] { parse_frame_range(bad, "--frames"); }).find("--frames"), std::string::npos) << bad;
}

TEST(FrameNumbers, LastRunOfDigitsInTheStem) {
  EXPECT_EQ(frame_number_of("frame_000017.png"), 17);
  EXPECT_EQ(frame_number_of("cam2_0031_cloth.png"), 31);
  EXPECT_EQ(frame_number_of("/a/b7/0000.jpg"), 0);
  EXPECT_EQ(frame_number_of("clip_000000000012_keypoints.json"), 12);
  EXPECT_EQ(frame_number_of("mask.png"), -1);
  EXPECT_EQ(frame_number_of("f99999999999.png"), -1);  // does not fit an int
}

TEST(FrameSequence, ImageFolderNumberedByName_SelectAndRead) {
  TempDir t("seq_folder");
  const std::string dir = t.dir.string();
  for (int n : {4, 5, 7, 10}) save_image(dir + "/f_" + std::to_string(n) + ".png", solid(20, 10, uint8_t(20 * n)));
  FrameSequence seq(dir);
  EXPECT_FALSE(seq.is_video());
  ASSERT_EQ(seq.size(), 4);
  // Name order is "f_10" < "f_4" < "f_5" < "f_7"; the numbers come from the names.
  std::vector<int> numbers;
  for (int p = 0; p < seq.size(); ++p) numbers.push_back(seq.number(p));
  EXPECT_EQ(numbers, (std::vector<int>{10, 4, 5, 7}));
  EXPECT_EQ(seq.read(1).at(0, 0, 0), 80);
  FrameRange r;
  r.first = 1;
  r.stride = 2;
  EXPECT_EQ(seq.select(r, "--frames"), (std::vector<int>{1, 3}));
  r.first = 9;
  EXPECT_NE(error_of([&] { seq.select(r, "--frames"); }).find("selects no frame"), std::string::npos);
  // Two files with one number: numbered by position instead.
  save_image(dir + "/g_5.png", solid(20, 10, 1));
  FrameSequence seq2(dir);
  EXPECT_EQ(seq2.number(4), 4);
}

TEST(FrameSequence, VideoFileReadForwardAndBack) {
  TempDir t("seq_video");
  const std::string video = (t.dir / "clip.avi").string();
  {
    cv::VideoWriter w(video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cv::Size(64, 48));
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 6; ++i) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(0, 0, 40 * i)));  // BGR: red grows
  }
  FrameSequence seq(video);
  EXPECT_TRUE(seq.is_video());
  ASSERT_EQ(seq.size(), 6);
  EXPECT_EQ(seq.number(5), 5);
  EXPECT_NEAR(seq.read(2).at(5, 5, 0), 80, 10);
  EXPECT_NEAR(seq.read(4).at(5, 5, 0), 160, 10);  // forward: decodes on
  EXPECT_NEAR(seq.read(1).at(5, 5, 0), 40, 10);   // back: reopens
  EXPECT_NE(error_of([&] { seq.read(6); }).find("out of range"), std::string::npos);
  EXPECT_NE(error_of([&] { FrameSequence((t.dir / "missing.mp4").string()); }).find("not found"), std::string::npos);
  fs::create_directories(t.dir / "empty");
  EXPECT_NE(error_of([&] { FrameSequence((t.dir / "empty").string()); }).find("no image"), std::string::npos);
}

TEST(OpenPoseFolder, FrameNumbersGapsAndSeveralPeople) {
  TempDir t("openpose_folder");
  const std::string dir = t.dir.string();
  // Frames 0, 1, 3 (2 is missing: a gap); frame 3 has two people.
  write_openpose(dir + "/walk_000000000000_keypoints.json", {person_at(10)});
  write_openpose(dir + "/walk_000000000001_keypoints.json", {person_at(12)});
  write_openpose(dir + "/walk_000000000003_keypoints.json", {person_at(50), person_at(14)});
  std::ofstream(dir + "/readme.txt") << "not keypoints";
  auto files = openpose_folder(dir);
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(files.count(2), 0u);
  EXPECT_EQ(fs::path(files.at(3)).filename(), "walk_000000000003_keypoints.json");
  EXPECT_EQ(read_openpose_people(files.at(3)).size(), 2u);
  // A second video's files in the same folder: named, or an error saying so.
  write_openpose(dir + "/run_000000000000_keypoints.json", {person_at(10)});
  EXPECT_NE(error_of([&] { openpose_folder(dir); }).find("several videos"), std::string::npos);
  EXPECT_EQ(openpose_folder(dir, "run").size(), 1u);
  EXPECT_EQ(openpose_folder(dir, "walk").size(), 3u);
  // An image folder through OpenPose: <image>_keypoints.json, numbered like the images.
  TempDir t2("openpose_images");
  write_openpose((t2.dir / "img_0007_keypoints.json").string(), {person_at(1)});
  write_openpose((t2.dir / "img_0009_keypoints.json").string(), {person_at(2)});
  auto by_image = openpose_folder(t2.dir.string());
  ASSERT_EQ(by_image.size(), 2u);
  EXPECT_EQ(by_image.count(7), 1u);
  TempDir t3("openpose_none");
  EXPECT_NE(error_of([&] { openpose_folder(t3.dir.string()); }).find("no OpenPose keypoint file"), std::string::npos);
  EXPECT_NE(error_of([&] { openpose_folder((t3.dir / "nope").string()); }).find("not a folder"), std::string::npos);
}

TEST(NumberedImages, MatchByNumberAndRefuseDuplicates) {
  TempDir t("numbered_masks");
  const std::string dir = t.dir.string();
  save_image(dir + "/000003_cloth.png", solid(4, 4, 255));
  save_image(dir + "/000001_cloth.png", solid(4, 4, 255));
  save_image(dir + "/unnumbered.png", solid(4, 4, 255));
  auto m = numbered_images(dir);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(fs::path(m.at(3)).filename(), "000003_cloth.png");
  save_image(dir + "/mask_3.png", solid(4, 4, 255));
  EXPECT_NE(error_of([&] { numbered_images(dir); }).find("frame number 3"), std::string::npos);
}
#endif
