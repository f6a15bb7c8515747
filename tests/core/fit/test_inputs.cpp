// Inputs of the fitting pipeline: images, crops, folders, video frames, cloth
// masks in each format and each bad-input case, GrabCut, OpenPose keypoints.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>

#include "core/io/image_io.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using namespace pd;

namespace {

std::string temp_dir(const std::string& name) { return process_temp_dir("pd_fit_inputs_" + name); }

ImageU8 make_image(int w, int h, int c, uint8_t fill = 0) {
  ImageU8 img;
  img.width = w;
  img.height = h;
  img.channels = c;
  img.data.assign(size_t(w) * h * c, fill);
  return img;
}

using pd_test::error_of;

}  // namespace

TEST(ImageIO, PngRoundTripAndTensor) {
  auto dir = temp_dir("png");
  ImageU8 img = make_image(37, 21, 3);
  for (int y = 0; y < 21; ++y)
    for (int x = 0; x < 37; ++x) {
      img.at(x, y, 0) = uint8_t(x * 5);
      img.at(x, y, 1) = uint8_t(y * 9);
      img.at(x, y, 2) = 7;
    }
  save_image(dir + "/a.png", img);
  ImageU8 back = load_image(dir + "/a.png");
  ASSERT_EQ(back.width, 37);
  ASSERT_EQ(back.height, 21);
  ASSERT_EQ(back.channels, 3);
  EXPECT_EQ(back.data, img.data);  // RGB order kept (no BGR swap leaks out)
  auto t = image_to_tensor(back);
  EXPECT_EQ(t.sizes(), (std::vector<int64_t>{3, 21, 37}));
  EXPECT_NEAR(t[0][3][10].item<float>(), 50 / 255.0f, 1e-6);
  EXPECT_EQ(tensor_to_image(t).data, img.data);
  // JPEG loads too (lossy: compare loosely).
  save_image(dir + "/a.jpg", img);
  ImageU8 j = load_image(dir + "/a.jpg");
  EXPECT_EQ(j.width, 37);
  EXPECT_NEAR(j.at(20, 10, 0), 100, 12);
}

TEST(ImageIO, BadFilesAreClearErrors) {
  auto dir = temp_dir("bad");
  EXPECT_NE(error_of([&] { load_image(dir + "/missing.png"); }).find("not found"), std::string::npos);
  std::ofstream(dir + "/junk.png") << "this is not a png";
  std::string e = error_of([&] { load_image(dir + "/junk.png"); });
  EXPECT_NE(e.find("junk.png"), std::string::npos);
  EXPECT_NE(e.find("not a readable image"), std::string::npos);
}

TEST(ImageIO, PersonCropMapsBoxToCentredSquare) {
  CropTransform c = person_crop({100, 50, 200, 450}, 512, 1.2);  // 100 x 400 box
  EXPECT_EQ(c.size, 512);
  auto centre = c.to_crop(150, 250);
  EXPECT_NEAR(centre[0], 256, 1e-9);
  EXPECT_NEAR(centre[1], 256, 1e-9);
  auto top = c.to_crop(150, 50);  // box height 400 -> side 480 -> top at 256 - 400/480*256
  EXPECT_NEAR(top[1], 256 - 400.0 / 480.0 * 256, 1e-9);
  auto back = c.to_original(top[0], top[1]);
  EXPECT_NEAR(back[0], 150, 1e-9);
  EXPECT_NEAR(back[1], 50, 1e-9);
  // The crop really resamples: a white dot at the box centre lands at the crop centre.
  ImageU8 img = make_image(300, 500, 3);
  for (int y = 245; y <= 255; ++y)
    for (int x = 145; x <= 155; ++x)
      for (int ch = 0; ch < 3; ++ch) img.at(x, y, ch) = 255;
  ImageU8 crop = apply_crop(img, c);
  EXPECT_EQ(crop.width, 512);
  EXPECT_GT(crop.at(256, 256, 0), 200);
  EXPECT_EQ(crop.at(100, 100, 0), 0);
}

TEST(ImageIO, FolderAndVideoFrames) {
  auto dir = temp_dir("video");
  ImageU8 img = make_image(16, 16, 3, 10);
  save_image(dir + "/b.png", img);
  save_image(dir + "/a.jpg", img);
  std::ofstream(dir + "/notes.txt") << "x";
  auto files = list_image_folder(dir);
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(fs::path(files[0]).filename(), "a.jpg");
  EXPECT_EQ(fs::path(files[1]).filename(), "b.png");

  std::string video = dir + "/clip.avi";
  {
    cv::VideoWriter w(video, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cv::Size(64, 48));
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 5; ++i) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(0, 0, 40 * i)));  // BGR: red grows
  }
  EXPECT_TRUE(is_video_file(video));
  EXPECT_EQ(video_frame_count(video), 5);
  ImageU8 f3 = read_video_frame(video, 3);
  EXPECT_EQ(f3.width, 64);
  EXPECT_NEAR(f3.at(10, 10, 0), 120, 10);  // red channel in RGB order
  EXPECT_NEAR(f3.at(10, 10, 2), 0, 10);
  EXPECT_NE(error_of([&] { read_video_frame(video, 9); }).find("out of range"), std::string::npos);
  std::ofstream(dir + "/junk.mp4") << "not a video";
  EXPECT_NE(error_of([&] { video_frame_count(dir + "/junk.mp4"); }), "");
  EXPECT_NE(error_of([&] { read_video_frame(dir + "/missing.mp4", 0); }).find("not found"), std::string::npos);
}

TEST(Mask, BinaryPngAndZeroOne) {
  auto dir = temp_dir("binary");
  ImageU8 m = make_image(20, 10, 1);
  for (int x = 5; x < 15; ++x) m.at(x, 4) = 255;
  save_image(dir + "/m.png", m);
  Mask mask = load_cloth_mask(dir + "/m.png", {}, 20, 10);
  EXPECT_EQ(mask.count(), 10u);
  EXPECT_EQ(mask.bbox(), (std::array<int, 4>{5, 4, 15, 5}));
  // A {0,1} mask is binary, not a label map of "hat".
  for (auto& v : m.data) v = v ? 1 : 0;
  save_image(dir + "/m01.png", m);
  EXPECT_EQ(load_cloth_mask(dir + "/m01.png").count(), 10u);
  // RGB binary (white cloth on black).
  ImageU8 rgb = make_image(20, 10, 3);
  for (int ch = 0; ch < 3; ++ch) rgb.at(3, 3, ch) = 255;
  save_image(dir + "/rgb.png", rgb);
  EXPECT_EQ(load_cloth_mask(dir + "/rgb.png").count(), 1u);
}

TEST(Mask, ParsingLabelMapsWithClasses) {
  auto dir = temp_dir("labels");
  ImageU8 m = make_image(10, 10, 1);
  // Row y gets label y*2: 0, 2 (hair), 4, 6 (dress), 8, 10 (jumpsuit), 12 (skirt), 14 (arm), 16, 18.
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) m.at(x, y) = uint8_t(2 * y);
  save_image(dir + "/parse.png", m);
  Mask def = load_cloth_mask(dir + "/parse.png");
  EXPECT_EQ(def.count(), 30u);  // rows with 6, 10, 12
  EXPECT_EQ(def.at(0, 3), 1);
  EXPECT_EQ(def.at(0, 7), 0);  // arm is not cloth
  MaskOptions opt;
  opt.classes = {2};
  EXPECT_EQ(load_cloth_mask(dir + "/parse.png", opt).count(), 10u);
  // Colour label map with the parsing palette.
  ImageU8 pal = make_image(10, 10, 3);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) {
      auto c = parsing_palette_color(y < 5 ? 5 : 14);  // upper-clothes above, left-arm below
      for (int ch = 0; ch < 3; ++ch) pal.at(x, y, ch) = c[ch];
    }
  save_image(dir + "/pal.png", pal);
  Mask pm = load_cloth_mask(dir + "/pal.png");
  EXPECT_EQ(pm.count(), 50u);
  EXPECT_EQ(pm.at(0, 0), 1);
  EXPECT_EQ(pm.at(0, 9), 0);
  // Classes that select nothing -> a clear "empty" error mentioning the classes.
  opt.classes = {19};
  EXPECT_NE(error_of([&] { load_cloth_mask(dir + "/parse.png", opt); }).find("classes"), std::string::npos);
}

TEST(Mask, RgbaAlphaMinusRed) {
  auto dir = temp_dir("rgba");
  ImageU8 m = make_image(8, 8, 4);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      m.at(x, y, 3) = 255;                 // person everywhere
      m.at(x, y, 0) = x < 3 ? 255 : 0;     // red marks non-cloth body parts
    }
  m.at(7, 7, 3) = 0;  // background
  save_image(dir + "/s.png", m);
  Mask mask = load_cloth_mask(dir + "/s.png");
  EXPECT_EQ(mask.count(), size_t(5 * 8 - 1));
  EXPECT_EQ(mask.at(0, 0), 0);
  EXPECT_EQ(mask.at(4, 0), 1);
  EXPECT_EQ(mask.at(7, 7), 0);
  MaskOptions opt;
  opt.format = MaskFormat::Labels;
  EXPECT_NE(error_of([&] { load_cloth_mask(dir + "/s.png", opt); }), "");
}

TEST(Mask, BadInputsAreClearErrors) {
  auto dir = temp_dir("maskbad");
  ImageU8 m = make_image(20, 10, 1);
  m.at(1, 1) = 255;
  save_image(dir + "/m.png", m);
  std::string e = error_of([&] { load_cloth_mask(dir + "/m.png", {}, 40, 20); });
  EXPECT_NE(e.find("20x10"), std::string::npos) << e;
  EXPECT_NE(e.find("40x20"), std::string::npos) << e;
  save_image(dir + "/empty.png", make_image(20, 10, 1));
  e = error_of([&] { load_cloth_mask(dir + "/empty.png"); });
  EXPECT_NE(e.find("empty"), std::string::npos) << e;
  MaskOptions allow;
  allow.allow_empty = true;
  EXPECT_EQ(load_cloth_mask(dir + "/empty.png", allow).count(), 0u);
  std::ofstream(dir + "/junk.png") << "\x89PNG garbage";
  e = error_of([&] { load_cloth_mask(dir + "/junk.png"); });
  EXPECT_NE(e.find("junk.png"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { load_cloth_mask(dir + "/none.png"); }).find("not found"), std::string::npos);
  EXPECT_NE(error_of([&] { parse_mask_format("jpeg"); }), "");
}

TEST(Mask, IouCropAndOverlay) {
  Mask a, b;
  a.width = b.width = 4;
  a.height = b.height = 1;
  a.data = {1, 1, 0, 0};
  b.data = {0, 1, 1, 0};
  EXPECT_NEAR(mask_iou(a, b), 1.0 / 3.0, 1e-12);
  // a's pixels outside b: one of its two; b's outside a: one of two; nothing set: 0.
  EXPECT_NEAR(mask_outside_fraction(a, b), 0.5, 1e-12);
  Mask none = a;
  none.data = {0, 0, 0, 0};
  EXPECT_EQ(mask_outside_fraction(none, b), 0.0);
  EXPECT_EQ(mask_outside_fraction(b, b), 0.0);
  EXPECT_EQ(mask_outside_fraction(a, none), 1.0);
  EXPECT_THROW(mask_outside_fraction(a, resize_mask(b, 8, 2)), Error);
  Mask c = resize_mask(a, 8, 2);
  EXPECT_EQ(c.count(), 8u);
  ImageU8 img = make_image(4, 1, 3, 100);
  ImageU8 ov = overlay_mask(img, a, {200, 0, 0}, 0.5f);
  EXPECT_EQ(ov.at(0, 0, 0), 150);
  EXPECT_EQ(ov.at(3, 0, 0), 100);
}

TEST(Mask, GrabCutFromBoxAndStrokes) {
  // A red garment on a noisy green background.
  const int W = 120, H = 100;
  ImageU8 img = make_image(W, H, 3);
  Mask truth;
  truth.width = W;
  truth.height = H;
  truth.data.assign(W * H, 0);
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> noise(-20, 20);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      bool in = (x - 60) * (x - 60) / 900.0 + (y - 50) * (y - 50) / 1225.0 < 1.0;
      truth.at(x, y) = in;
      int r = in ? 200 : 40, g = in ? 40 : 160, b = 50;
      img.at(x, y, 0) = uint8_t(std::clamp(r + noise(rng), 0, 255));
      img.at(x, y, 1) = uint8_t(std::clamp(g + noise(rng), 0, 255));
      img.at(x, y, 2) = uint8_t(std::clamp(b + noise(rng), 0, 255));
    }
  GrabCutInput in;
  in.box = {25, 10, 95, 90};
  Mask m = grabcut_mask(img, in);
  EXPECT_GT(mask_iou(m, truth), 0.9);
  // Strokes override: a background stroke in the middle of the garment removes it there.
  in.background_strokes = {{60, 50}};
  in.stroke_radius = 5;
  in.init = &m;
  Mask m2 = grabcut_mask(img, in);
  EXPECT_EQ(m2.at(60, 50), 0);
  EXPECT_EQ(m2.at(60, 30), 1);
  GrabCutInput none;
  EXPECT_NE(error_of([&] { grabcut_mask(img, none); }), "");
}

TEST(Keypoints, OpenPoseRoundTripBody25AndCoco18) {
  auto dir = temp_dir("kp");
  PersonKeypoints a, b;
  a.layout = KeypointLayout::Body25;
  for (int k = 0; k < kBody25Count; ++k) a.points[k] = {10.0f + k, 20.0f + 2 * k, 0.5f + 0.01f * k};
  b.layout = KeypointLayout::Coco18;
  for (int q = 0; q < kCoco18Count; ++q) b.points[kCoco18ToBody25[q]] = {100.0f + q, 5.0f * q, 0.9f};
  write_openpose(dir + "/k.json", {a, b});
  auto people = read_openpose_people(dir + "/k.json");
  ASSERT_EQ(people.size(), 2u);
  EXPECT_EQ(people[0].layout, KeypointLayout::Body25);
  EXPECT_EQ(people[1].layout, KeypointLayout::Coco18);
  for (int k = 0; k < kBody25Count; ++k) {
    EXPECT_FLOAT_EQ(people[0].points[k].x, a.points[k].x);
    EXPECT_FLOAT_EQ(people[0].points[k].y, a.points[k].y);
    EXPECT_FLOAT_EQ(people[0].points[k].confidence, a.points[k].confidence);
    EXPECT_FLOAT_EQ(people[1].points[k].x, b.points[k].x);
  }
  EXPECT_EQ(people[1].points[8].confidence, 0.0f);  // COCO has no mid-hip
  EXPECT_EQ(people[1].points[11].x, 110.0f);        // COCO 10 (r_ankle) -> BODY_25 11
  // Writing again gives the same text (layout preserved).
  write_openpose(dir + "/k2.json", people);
  std::ifstream f1(dir + "/k.json"), f2(dir + "/k2.json");
  std::string s1((std::istreambuf_iterator<char>(f1)), {}), s2((std::istreambuf_iterator<char>(f2)), {});
  EXPECT_EQ(s1, s2);
  // Largest person: b spans 100..117 x 0..85 (area 1445) vs a 24 x 48 (1152).
  EXPECT_EQ(read_openpose(dir + "/k.json").layout, KeypointLayout::Coco18);
  EXPECT_EQ(read_openpose(dir + "/k.json", 0).layout, KeypointLayout::Body25);
  EXPECT_NE(error_of([&] { read_openpose(dir + "/k.json", 2); }).find("out of range"), std::string::npos);
}

TEST(Keypoints, MalformedJsonIsAClearError) {
  EXPECT_NE(error_of([] { parse_openpose_json("{", "x.json"); }).find("not valid JSON"), std::string::npos);
  EXPECT_NE(error_of([] { parse_openpose_json("{\"a\":1}", "x.json"); }).find("people"), std::string::npos);
  std::string e = error_of([] { parse_openpose_json("{\"people\":[{\"pose_keypoints_2d\":[1,2,3]}]}", "x.json"); });
  EXPECT_NE(e.find("people[0].pose_keypoints_2d"), std::string::npos) << e;
  EXPECT_NE(e.find("75"), std::string::npos);
  std::string bad = "{\"people\":[{\"pose_keypoints_2d\":[";
  for (int i = 0; i < 75; ++i) bad += (i ? "," : "") + std::string(i == 4 ? "\"x\"" : "1");
  bad += "]}]}";
  EXPECT_NE(error_of([&] { parse_openpose_json(bad, "x.json"); }).find("not a number"), std::string::npos);
  EXPECT_TRUE(parse_openpose_json("{\"people\":[]}", "x.json").empty());
}

TEST(Image, ConcatHorizontalPlacesImagesLeftToRightWithAGap) {
  auto solid = [](int w, int h, uint8_t v) {
    pd::ImageU8 im;
    im.width = w;
    im.height = h;
    im.channels = 3;
    im.data.assign(size_t(w) * h * 3, v);
    return im;
  };
  pd::ImageU8 r = pd::concat_horizontal({solid(3, 2, 10), solid(5, 2, 20)}, 2, 255);
  EXPECT_EQ(r.width, 3 + 2 + 5);
  EXPECT_EQ(r.height, 2);
  EXPECT_EQ(r.at(2, 1, 0), 10);
  EXPECT_EQ(r.at(3, 0, 1), 255);
  EXPECT_EQ(r.at(4, 1, 2), 255);
  EXPECT_EQ(r.at(5, 0, 0), 20);
  EXPECT_EQ(r.at(9, 1, 2), 20);
  EXPECT_THROW(pd::concat_horizontal({solid(3, 2, 0), solid(3, 3, 0)}), pd::Error);
  EXPECT_THROW(pd::concat_horizontal({}), pd::Error);
}
