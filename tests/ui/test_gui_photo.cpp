// The photo inputs (Input, Mask, Keypoints steps): the first launch opens the Input step with the
// bundled sample; a chosen photo (file, folder, video) is the backdrop at once; mask import errors
// keep the previous mask; GrabCut from a dragged box runs as a job in the real loop; strokes and
// undo; keypoint drag, missing/re-place, undo, OpenPose save round trip; the fit takes the current
// mask and keypoints.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/fit/fit_session.h"
#include "core/io/image_io.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"
#include "core/util/files.h"
#include "render/scene.h"
#include "tests/ui/gui_test_util.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/panels.h"
#include "ui/viewport.h"

namespace fs = std::filesystem;
using namespace pd::ui;
using pd::ui::testing::have_display;
using pd::ui::testing::TempDir;
using pd::ui::testing::window_options;

namespace {

constexpr int kW = 320, kH = 240;
constexpr int kRx0 = 100, kRy0 = 60, kRx1 = 220, kRy1 = 180;  // the bright rectangle (x1, y1 exclusive)

// Dark noisy background with a bright rectangle.
pd::ImageU8 rectangle_image(uint8_t shade = 0) {
  pd::ImageU8 img{kW, kH, 3, std::vector<uint8_t>(size_t(kW) * kH * 3)};
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const bool in = x >= kRx0 && x < kRx1 && y >= kRy0 && y < kRy1;
      const int noise = (x * 7 + y * 13) % 11;
      img.at(x, y, 0) = uint8_t(in ? 230 - noise : 20 + noise + shade);
      img.at(x, y, 1) = uint8_t(in ? 210 - noise : 25 + noise);
      img.at(x, y, 2) = uint8_t(in ? 190 - noise : 35 + noise);
    }
  return img;
}

double rectangle_iou(const MaskImage& m) {
  long inter = 0, uni = 0;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const bool a = m.data[size_t(y) * m.width + x] != 0;
      const bool b = x >= kRx0 && x < kRx1 && y >= kRy0 && y < kRy1;
      inter += a && b;
      uni += a || b;
    }
  return uni ? double(inter) / uni : 0.0;
}

void write_mask_png(const fs::path& path, int w, int h, bool empty) {
  pd::Mask m{w, h, std::vector<uint8_t>(size_t(w) * h, 0)};
  if (!empty)
    for (int y = h / 4; y < h / 2; ++y)
      for (int x = w / 4; x < w / 2; ++x) m.at(x, y) = 1;
  pd::ImageU8 img = pd::mask_to_image(m);
  pd::save_image(path.string(), img);
}

}  // namespace

TEST(GuiPhoto, FirstLaunchOpensInputWithTheSampleAndALaterLaunchRestoresTheStep) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("pd_gui_first_launch");
  GuiOptions opt = window_options(3, 1000, 700);
  opt.state_file = (tmp.dir / "ui_state.json").string();
  std::ofstream(opt.state_file).close();  // an empty state file: a first launch
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    checked = true;
    EXPECT_EQ(s.current_step, Step::Input);
    EXPECT_TRUE(s.photo.error.empty()) << s.photo.error;
    EXPECT_EQ(s.photo.width, 600);
    EXPECT_EQ(s.photo.height, 800);
    EXPECT_GT(s.mask_edit.mask.count(), 1000u);
    ASSERT_NE(current_person(s), nullptr);
    EXPECT_GE(current_person(s)->num_detected(), 15);
    EXPECT_TRUE(Viewport::image_view(s));
    const pd::render::Scene& sc = v.scene();
    EXPECT_FALSE(sc.backdrop.empty());
    EXPECT_TRUE(sc.backdrop.visible);
    EXPECT_EQ(sc.backdrop.camera.width, 600);
    EXPECT_EQ(sc.backdrop.camera.height, 800);
    EXPECT_FALSE(sc.mask.empty());
    EXPECT_TRUE(sc.keypoints.visible);
    EXPECT_FALSE(s.overlays.keypoint_lines_world.empty()) << "no skeleton between the keypoints";
  };
  run_gui(opt);
  ASSERT_TRUE(checked);
  // The saved step comes back on the next launch (here: Outfit, edited into the saved state).
  nlohmann::json j = nlohmann::json::parse(pd::read_file(opt.state_file));
  EXPECT_EQ(j.at("current_step").get<std::string>(), "Input");  // saved by name
  j["current_step"] = "Outfit";
  pd::write_file_atomic(opt.state_file, j.dump());
  checked = false;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    checked = true;
    EXPECT_EQ(s.current_step, Step::Outfit);
    EXPECT_TRUE(v.scene().backdrop.empty()) << "the photo is loaded only by the photo steps";
  };
  run_gui(opt);
  EXPECT_TRUE(checked);
}

TEST(GuiPhoto, AChosenImageFolderOrVideoIsTheBackdropAtOnce) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("pd_gui_photo_folder");
  fs::create_directories(tmp.dir / "frames");
  pd::save_image((tmp.dir / "frames" / "a.png").string(), rectangle_image(0));
  pd::save_image((tmp.dir / "frames" / "b.png").string(), rectangle_image(120));
  GuiOptions opt = window_options(4, 1000, 700);
  std::vector<bool> shown;
  unsigned long v0 = 0;
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) {
      EXPECT_TRUE(load_photo(s, (tmp.dir / "frames").string())) << s.photo.error;
      v0 = s.overlays.version;
    } else if (i == 2) {
      EXPECT_TRUE(set_photo_frame(s, 1)) << s.photo.error;
      EXPECT_GT(s.overlays.version, v0);
    }
  };
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    checked = true;
    EXPECT_EQ(s.photo.frame_count, 2);
    EXPECT_EQ(s.photo.frame, 1);
    EXPECT_EQ(fs::path(s.photo.image_file).filename(), "b.png");
    EXPECT_EQ(s.photo.rgb[0], 20 + 120);  // the second image's red
    EXPECT_EQ(v.scene().backdrop.camera.width, kW);
    EXPECT_TRUE(v.scene().backdrop.visible);
    // A missing path: the error names it, the photo stays.
    EXPECT_FALSE(load_photo(s, (tmp.dir / "nope.png").string()));
    EXPECT_NE(s.photo.error.find("nope.png"), std::string::npos) << s.photo.error;
    EXPECT_EQ(s.photo.width, kW);
  };
  pd::render::RgbaImage shot;
  opt.on_screenshot = [&](const pd::render::RgbaImage& img) { shot = img; };
  run_gui(opt);
  ASSERT_TRUE(checked);
  // The rectangle is drawn in the viewport (bright pixels in the middle of the window).
  long bright = 0;
  for (int y = 200; y < 500; ++y)
    for (int x = 300; x < 700; ++x) bright += shot.at(x, y)[0] > 180 && shot.at(x, y)[1] > 160;
  EXPECT_GT(bright, 2000) << "the photo is not drawn";
}

TEST(GuiPhoto, MaskImportErrorsKeepThePreviousMask) {
  TempDir tmp("pd_gui_mask_import");
  pd::save_image((tmp.dir / "photo.png").string(), rectangle_image());
  write_mask_png(tmp.dir / "good.png", kW, kH, false);
  write_mask_png(tmp.dir / "small.png", kW / 2, kH / 2, false);
  write_mask_png(tmp.dir / "empty.png", kW, kH, true);
  std::ofstream(tmp.dir / "garbage.png") << "not a png";
  AppState s;
  EXPECT_FALSE(import_mask(s, (tmp.dir / "good.png").string()));  // no photo yet
  EXPECT_NE(s.mask_edit.mask_error.find("photo"), std::string::npos) << s.mask_edit.mask_error;
  ASSERT_TRUE(load_photo(s, (tmp.dir / "photo.png").string())) << s.photo.error;
  ASSERT_TRUE(import_mask(s, (tmp.dir / "good.png").string())) << s.mask_edit.mask_error;
  const MaskImage good = s.mask_edit.mask;
  EXPECT_EQ(good.count(), size_t(kW / 4) * (kH / 4));
  EXPECT_FALSE(s.overlays.mask_rgba.empty());
  struct Case { const char* file; std::vector<std::string> words; };
  const std::vector<Case> cases = {{"small.png", {"small.png", "160", "320"}},
                                   {"empty.png", {"empty.png", "empty"}},
                                   {"garbage.png", {"garbage.png"}},
                                   {"missing.png", {"missing.png"}}};
  for (const Case& c : cases) {
    EXPECT_FALSE(import_mask(s, (tmp.dir / c.file).string())) << c.file;
    for (const std::string& w : c.words)
      EXPECT_NE(s.mask_edit.mask_error.find(w), std::string::npos) << c.file << ": " << s.mask_edit.mask_error;
    EXPECT_EQ(s.mask_edit.mask.data, good.data) << c.file << " replaced the mask";
  }
  // A label map with the clothing-class chooser: only the chosen ids are cloth.
  pd::ImageU8 labels{kW, kH, 1, std::vector<uint8_t>(size_t(kW) * kH, 0)};
  for (int x = 0; x < kW; ++x) labels.at(x, 10) = 5, labels.at(x, 20) = 13;  // upper-clothes, face
  pd::save_image((tmp.dir / "labels.png").string(), labels);
  s.mask_edit.mask_format = 2;
  ASSERT_TRUE(import_mask(s, (tmp.dir / "labels.png").string())) << s.mask_edit.mask_error;
  EXPECT_EQ(s.mask_edit.mask.count(), size_t(kW));
  EXPECT_EQ(s.mask_edit.mask.data[size_t(10) * kW], 1);
  EXPECT_EQ(s.mask_edit.mask.data[size_t(20) * kW], 0);
  // Undo goes back to the previous import; saving writes a PNG that reads back the same.
  ASSERT_TRUE(undo_mask(s));
  EXPECT_EQ(s.mask_edit.mask.data, good.data);
  ASSERT_TRUE(save_mask_file(s, (tmp.dir / "out" / "saved.png").string())) << s.mask_edit.mask_error;
  const pd::Mask back = pd::load_cloth_mask((tmp.dir / "out" / "saved.png").string());
  EXPECT_EQ(back.data, good.data);
}

TEST(GuiPhoto, GrabCutFromADraggedBoxRunsAsAJobThenStrokesAndUndo) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("pd_gui_grabcut");
  pd::save_image((tmp.dir / "photo.png").string(), rectangle_image());
  GuiOptions opt = window_options(400, 1000, 700);  // ends early (quit)
  opt.screenshot_path = pd::ui::testing::screenshot_path("gui_mask_grabcut.png");
  opt.configure = [](AppState& s) { s.current_step = Step::Mask; s.view.show_body = false; };
  int released_at = -1, mask_at = -1, frames_while_running = 0;
  MaskImage after_grabcut, after_stroke;
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) {
      ASSERT_TRUE(load_photo(s, (tmp.dir / "photo.png").string())) << s.photo.error;
      s.mask_edit.tool = MaskTool::Box;
      mask_tool_press(s, kRx0 - 12, kRy0 - 12);  // the mouse, in image pixels
    } else if (i == 1) {
      mask_tool_drag(s, 180, 150);
    } else if (i == 2) {
      mask_tool_release(s, kRx1 + 12, kRy1 + 12);
      released_at = i;
      EXPECT_TRUE(s.mask_edit.mask.empty()) << "GrabCut ran on the UI thread";
    } else if (mask_at < 0) {
      frames_while_running += grabcut_running(s);
      if (!s.mask_edit.mask.empty()) {
        mask_at = i;
        after_grabcut = s.mask_edit.mask;
        // A background stroke across the rectangle, with the brush.
        s.mask_edit.tool = MaskTool::Background;
        s.mask_edit.brush_px = 6;
        mask_tool_press(s, kRx0 + 10, 120);
      } else if (i > 390) {
        s.quit = true;
      }
    } else if (i == mask_at + 1) {
      mask_tool_drag(s, 160, 120);
    } else if (i == mask_at + 2) {
      mask_tool_release(s, kRx1 - 10, 120);
      after_stroke = s.mask_edit.mask;
    } else if (i == mask_at + 3) {
      s.quit = true;
    }
  };
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    checked = true;
    ASSERT_GT(mask_at, released_at) << "no GrabCut result: " << s.mask_edit.mask_error;
    EXPECT_TRUE(s.mask_edit.mask_error.empty()) << s.mask_edit.mask_error;
    const double iou = rectangle_iou(after_grabcut);
    std::printf("GrabCut IoU %.3f, result %d frames after the release (%d frames while running)\n", iou,
                mask_at - released_at, frames_while_running);
    EXPECT_GT(iou, 0.8);
    EXPECT_FALSE(v.scene().mask.empty());
    EXPECT_TRUE(v.scene().mask.visible);
    // The stroke cleared a band through the rectangle; undo brings the GrabCut mask back.
    ASSERT_EQ(after_stroke.data.size(), after_grabcut.data.size());
    EXPECT_LT(after_stroke.count() + 1000, after_grabcut.count());
    EXPECT_EQ(after_stroke.data[size_t(120) * kW + 160], 0);
    EXPECT_EQ(after_stroke.data[size_t(100) * kW + 160], 1);
    ASSERT_TRUE(undo_mask(s));
    EXPECT_EQ(s.mask_edit.mask.data, after_grabcut.data);
    // Re-run with a foreground stroke on the current mask: a job again.
    mask_stroke_begin(s, 160, 120, true);
    mask_stroke_end(s);
    ASSERT_TRUE(start_grabcut(s, {0, 0, 0, 0})) << s.mask_edit.mask_error;
    s.mask_edit.grabcut_job.wait();
    update_photo(s);
    EXPECT_GT(rectangle_iou(s.mask_edit.mask), 0.8);
  };
  run_gui(opt);
  EXPECT_TRUE(checked);
}

TEST(GuiPhoto, KeypointsDragUndoMissingSaveAndTheFitUsesThem) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("pd_gui_keypoints");
  GuiOptions opt = window_options(8, 1000, 700);
  opt.configure = [&](AppState& s) {
    s.current_step = Step::Keypoints;  // loads the sample inputs
    s.fit.out_dir = (tmp.dir / "session").string();
  };
  pd::Keypoint wrist0{};
  opt.on_frame = [&](AppState& s, int i) {
    const int kWrist = 4;
    if (i == 0) {
      ASSERT_NE(current_person(s), nullptr) << s.keypoints_edit.keypoints_error;
      wrist0 = current_person(s)->points[kWrist];
      ASSERT_GT(wrist0.confidence, 0);
      EXPECT_EQ(keypoint_at(s, wrist0.x + 3, wrist0.y - 2, 8), kWrist);  // image-space hit test
      EXPECT_EQ(keypoint_at(s, wrist0.x + 300, wrist0.y, 8), -1);
      keypoint_press(s, wrist0.x + 3, wrist0.y - 2, 8);
    } else if (i == 1) {
      keypoint_drag(s, wrist0.x + 20, wrist0.y + 10);
    } else if (i == 2) {
      keypoint_drag(s, wrist0.x + 40, wrist0.y + 25);
      keypoint_release(s);
    }
  };
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    checked = true;
    const int kWrist = 4, kNose = 0;
    pd::PersonKeypoints* p = current_person(s);
    ASSERT_NE(p, nullptr);
    EXPECT_FLOAT_EQ(p->points[kWrist].x, wrist0.x + 40);
    EXPECT_FLOAT_EQ(p->points[kWrist].y, wrist0.y + 25);
    EXPECT_TRUE(v.scene().keypoints.visible);
    EXPECT_FALSE(v.scene().body.visible) << "the body covers the photo while the keypoints are edited";
    // The shown keypoint moved too: it projects onto its new pixel through the working camera.
    bool found = false;
    for (size_t k = 0; k < s.overlays.keypoints_px.size() / 3; ++k)
      if (s.overlays.keypoints_px[k * 3] == p->points[kWrist].x) {
        const glm::vec2 uv = pd::render::project(
            v.scene().backdrop.camera, {s.overlays.keypoints_world[k * 3], s.overlays.keypoints_world[k * 3 + 1], s.overlays.keypoints_world[k * 3 + 2]});
        EXPECT_NEAR(uv.x, wrist0.x + 40, 0.05);
        EXPECT_NEAR(uv.y, wrist0.y + 25, 0.05);
        found = true;
      }
    EXPECT_TRUE(found);
    // One undo step for the whole drag.
    ASSERT_TRUE(undo_keypoints(s));
    EXPECT_FLOAT_EQ(p->points[kWrist].x, wrist0.x);
    EXPECT_FLOAT_EQ(p->points[kWrist].y, wrist0.y);
    EXPECT_FALSE(undo_keypoints(s));
    // Missing, then re-placed with a click.
    const pd::Keypoint nose = p->points[kNose];
    set_keypoint(s, kNose, nose.x, nose.y, 0.0f);
    EXPECT_EQ(keypoint_at(s, nose.x, nose.y, 4), -1);
    s.keypoints_edit.selected = kNose;
    s.keypoints_edit.placing = true;
    keypoint_press(s, 100, 90, 8);
    EXPECT_FLOAT_EQ(p->points[kNose].x, 100);
    EXPECT_FLOAT_EQ(p->points[kNose].confidence, 1.0f);
    // Save + load round trip.
    const std::string out = (tmp.dir / "kp" / "edited.json").string();
    ASSERT_TRUE(save_keypoints_file(s, out)) << s.keypoints_edit.keypoints_error;
    const auto people = pd::read_openpose_people(out);
    ASSERT_EQ(people.size(), s.keypoints_edit.people.size());
    for (int k = 0; k < pd::kBody25Count; ++k) {
      EXPECT_NEAR(people[s.keypoints_edit.person].points[k].x, p->points[k].x, 1e-3) << k;
      EXPECT_NEAR(people[s.keypoints_edit.person].points[k].y, p->points[k].y, 1e-3) << k;
      EXPECT_NEAR(people[s.keypoints_edit.person].points[k].confidence, p->points[k].confidence, 1e-4) << k;
    }
    // The fit takes the current keypoints and mask from memory; its session saves them (a short
    // outfit schedule keeps this fast).
    mask_stroke_begin(s, 5, 5, true);
    mask_stroke_end(s);
    std::ofstream(tmp.dir / "tiny.json") << R"({"starts": 2, "coarse_iterations": 2, "refine_iterations": 2, "eval_every": 1})";
    s.fit.outfit_config = (tmp.dir / "tiny.json").string();
    start_fit(s);
    s.fit.job.wait();
    ASSERT_EQ(s.fit.job.state(), pd::Job::State::Done) << s.fit.job.error();
    const pd::FitSession session = pd::load_session((tmp.dir / "session").string());
    EXPECT_TRUE(session.mask_source.edited);
    EXPECT_TRUE(session.keypoints_source.edited);
    const auto fitted = pd::read_openpose((tmp.dir / "session" / pd::kSessionEditedKeypoints).string(), 0);
    EXPECT_FLOAT_EQ(fitted.points[kNose].x, 100);
    const pd::Mask m = pd::load_cloth_mask((tmp.dir / "session" / pd::kSessionEditedMask).string());
    EXPECT_EQ(m.data, s.mask_edit.mask.data);
    EXPECT_EQ(session.inputs.mask, (tmp.dir / "session" / pd::kSessionEditedMask).string());
  };
  run_gui(opt);
  EXPECT_TRUE(checked);
}

TEST(GuiPhoto, SeveralPeoplePickTheLargestAndSwitch) {
  TempDir tmp("pd_gui_people");
  pd::PersonKeypoints small, big;
  for (int k = 0; k < pd::kBody25Count; ++k) {
    small.points[k] = {10.0f + k, 10.0f + k, 0.8f};
    big.points[k] = {50.0f + 6 * k, 20.0f + 8 * k, 0.9f};
  }
  pd::write_openpose((tmp.dir / "two.json").string(), {small, big});
  pd::save_image((tmp.dir / "photo.png").string(), rectangle_image());
  AppState s;
  ASSERT_TRUE(load_photo(s, (tmp.dir / "photo.png").string()));
  ASSERT_TRUE(import_keypoints(s, (tmp.dir / "two.json").string())) << s.keypoints_edit.keypoints_error;
  EXPECT_EQ(s.keypoints_edit.people.size(), 2u);
  EXPECT_EQ(s.keypoints_edit.person, 1);
  EXPECT_EQ(s.overlays.keypoints_px.size(), 25u * 3);
  EXPECT_FLOAT_EQ(s.overlays.keypoints_px[0], 50.0f);
  ASSERT_TRUE(select_person(s, 0));
  EXPECT_FLOAT_EQ(s.overlays.keypoints_px[0], 10.0f);
  EXPECT_FALSE(select_person(s, 2));
  std::ofstream(tmp.dir / "bad.json") << R"({"people": [{"pose_keypoints_2d": [1, 2, 3]}]})";
  EXPECT_FALSE(import_keypoints(s, (tmp.dir / "bad.json").string()));
  EXPECT_NE(s.keypoints_edit.keypoints_error.find("bad.json"), std::string::npos) << s.keypoints_edit.keypoints_error;
  EXPECT_EQ(s.keypoints_edit.people.size(), 2u) << "a bad file replaced the keypoints";
}
