// GUI smoke tests: the real UI loop in a GLFW window (needs a display: the test
// command runs under xvfb-run; skipped when DISPLAY is unset).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <functional>

#include "render/image.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/viewport.h"
#include "tests/ui/gui_test_util.h"

namespace fs = std::filesystem;
using namespace pd::ui;
using pd::ui::testing::have_display;

namespace {

struct RegionStats {
  double mean[3] = {0, 0, 0};
  double distinct_fraction = 0;  // pixels differing from `ref` by > 30
};
RegionStats stats(const pd::render::RgbaImage& img, int x0, int y0, int x1, int y1, const uint8_t ref[3]) {
  RegionStats s;
  long n = 0, distinct = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const uint8_t* p = img.at(x, y);
      for (int c = 0; c < 3; ++c) s.mean[c] += p[c];
      int d = 0;
      for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(p[c]) - int(ref[c])));
      distinct += d > 30;
      ++n;
    }
  for (double& m : s.mean) m /= std::max(1L, n);
  s.distinct_fraction = double(distinct) / std::max(1L, n);
  return s;
}
}  // namespace

TEST(Gui, WindowShowsPanelsAndTheBody) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  pd::render::RgbaImage shot;
  GuiOptions opt;
  opt.frames = 4;
  opt.width = 1000;
  opt.height = 700;
  opt.configure = [](AppState& s) {
    s.view.background = {0.0f, 0.4f, 0.0f};  // green viewport: neither the dark panels nor the light body
    s.view.show_points = false;
  };
  opt.on_screenshot = [&](const pd::render::RgbaImage& img) { shot = img; };
  const GuiResult r = run_gui(opt);
  ASSERT_TRUE(r.body_loaded);
  ASSERT_EQ(shot.width, 1000);
  ASSERT_EQ(shot.height, 700);
  EXPECT_EQ(r.frame_ms.size(), 4u);

  const uint8_t green[3] = {0, 102, 0};
  // Left panel (workflow, x < 220) and right panel (controls, x > 1000 - 350): ImGui's dark
  // window background with text, not the green viewport.
  const RegionStats left = stats(shot, 5, 60, 200, 600, green);
  const RegionStats right = stats(shot, 680, 60, 995, 600, green);
  EXPECT_GT(left.distinct_fraction, 0.9);
  EXPECT_GT(right.distinct_fraction, 0.9);
  // Text makes the panels non-uniform: some bright pixels.
  const uint8_t panel_bg[3] = {uint8_t(left.mean[0]), uint8_t(left.mean[1]), uint8_t(left.mean[2])};
  EXPECT_GT(stats(shot, 5, 30, 215, 400, panel_bg).distinct_fraction, 0.005);
  // Centre viewport: green background with the light body in the middle.
  const RegionStats centre = stats(shot, 230, 40, 640, 660, green);
  EXPECT_GT(centre.distinct_fraction, 0.04) << "no body in the viewport";
  EXPECT_LT(centre.distinct_fraction, 0.6) << "viewport not showing the background";
  const RegionStats middle = stats(shot, 415, 230, 455, 320, green);  // the torso
  EXPECT_GT(middle.distinct_fraction, 0.8);
  EXPECT_GT(middle.mean[0], 80.0);
}

TEST(Gui, StatePersistsBetweenRuns) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  const fs::path dir = fs::temp_directory_path() / ("pd_gui_state_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  GuiOptions opt;
  opt.frames = 2;
  opt.width = 800;
  opt.height = 600;
  opt.state_file = (dir / "ui_state.json").string();
  opt.configure = [](AppState& s) {
    s.params.betas[1] = -1.5f;
    s.view.show_points = true;
    apply_preset(s, "walk");
  };
  run_gui(opt);
  ASSERT_TRUE(fs::exists(opt.state_file));
  float beta1 = 0.0f;
  bool points = false;
  std::string preset;
  int width = 0;
  opt.configure = [&](AppState& s) {
    beta1 = s.params.betas[1];
    points = s.view.show_points;
    preset = s.preset;
    width = s.window_width;
  };
  opt.width = opt.height = 0;  // take the saved window size
  const GuiResult r = run_gui(opt);
  EXPECT_FLOAT_EQ(beta1, -1.5f);
  EXPECT_TRUE(points);
  EXPECT_EQ(preset, "walk");
  EXPECT_EQ(width, 800);
  EXPECT_EQ(r.points, 8192);
  fs::remove_all(dir);
}

TEST(Gui, ScreenshotCommandWritesTheWindow) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  const fs::path dir = fs::temp_directory_path() / ("pd_gui_shot_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path out = dir / "shot.png";
  const std::string cmd = "XDG_STATE_HOME=" + dir.string() + " " + PD_TEST_BINARY + " --screenshot " +
                          out.string() + " --frames 3 --window 900x640 > " + (dir / "log.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const pd::render::RgbaImage img = pd::render::load_image(out.string());
  EXPECT_EQ(img.width, 900);
  EXPECT_EQ(img.height, 640);
  EXPECT_TRUE(fs::exists(dir / "pointdrape" / "ui_state.json"));  // state saved into XDG_STATE_HOME
  fs::remove_all(dir);
}

namespace {
// The viewport keeps its last frame and re-renders only when the scene's key changes:
// a still scene is drawn once and copied after; the kept frame is pixel-identical to a
// fresh render; a change of the camera or of the outfit re-renders.
TEST(Gui, ViewportFrameCacheRerendersOnlyOnChange) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  auto run = [](bool cache, std::function<void(AppState&, int)> on_frame, long* rendered, long* reused) {
    GuiOptions opt = pd::ui::testing::window_options(12, 900, 600);
    opt.frame_cache = cache;
    opt.skip_unchanged = false;  // every frame draws the viewport (kept or fresh)
    opt.configure = [](AppState& s) { s.current_step = Step::PoseShape; };  // Pose & Shape: the body, no photo
    opt.on_frame = std::move(on_frame);
    pd::render::RgbaImage shot;
    opt.on_screenshot = [&](const pd::render::RgbaImage& img) { shot = img; };
    opt.on_exit = [&](AppState&, Viewport& v) {
      *rendered = v.frame_cache().rendered();
      *reused = v.frame_cache().reused();
    };
    const GuiResult r = run_gui(opt);
    EXPECT_TRUE(r.body_loaded);
    return shot;
  };
  long rendered = 0, reused = 0;
  const pd::render::RgbaImage still = run(true, nullptr, &rendered, &reused);
  EXPECT_LE(rendered, 3) << "a still scene was re-rendered every frame";
  EXPECT_GE(reused, 9);
  long r2 = 0, u2 = 0;
  const pd::render::RgbaImage fresh = run(false, nullptr, &r2, &u2);
  EXPECT_EQ(u2, 0);
  ASSERT_EQ(still.rgba.size(), fresh.rgba.size());
  // The viewport's middle (the panels show frame times, which differ run to run).
  const int x0 = still.width * 3 / 10, x1 = still.width * 11 / 20, y0 = still.height / 10, y1 = still.height * 9 / 10;
  // (Drawn at another viewport offset the rasteriser rounds differently: channels may be off by 1,
  // and an edge pixel or two by more, depending on the CPU llvmpipe compiles for. A stale or
  // misplaced frame changes thousands of pixels.)
  EXPECT_LT(pd::ui::testing::changed_fraction(still, fresh, x0, y0, x1, y1, 1), 1e-4)
      << "the kept frame differs from a fresh render";
  // Turning the camera every frame re-renders every frame, and the picture follows it.
  long r3 = 0, u3 = 0;
  const pd::render::RgbaImage turned =
      run(true, [](AppState& s, int) { s.camera.yaw_deg += 7.0f; }, &r3, &u3);
  EXPECT_GE(r3, 12);
  EXPECT_GT(pd::ui::testing::changed_fraction(still, turned, x0, y0, x1, y1), 0.01);
}

// The interactive loop's pacing: the rest of the frame period, 1/20 s idle and 1/40 s while
// background work runs; nothing when the frame already took that long.
TEST(Gui, FrameWaitIsTheRestOfThePeriod) {
  EXPECT_NEAR(pd::ui::frame_wait_seconds(false, 0.0), 0.05, 1e-9);
  EXPECT_NEAR(pd::ui::frame_wait_seconds(true, 0.0), 0.025, 1e-9);
  EXPECT_NEAR(pd::ui::frame_wait_seconds(false, 0.03), 0.02, 1e-9);
  EXPECT_EQ(pd::ui::frame_wait_seconds(true, 0.03), 0.0);
  EXPECT_EQ(pd::ui::frame_wait_seconds(false, 0.2), 0.0);
}

// With the app's pacing and nothing happening the loop waits for input between frames instead
// of drawing back to back (frames mode without it never waits).
TEST(Gui, AppPacingWaitsBetweenFramesWhenNothingHappens) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  auto run = [](bool paced) {
    GuiOptions opt = pd::ui::testing::window_options(8, 900, 600);
    opt.app_pacing = paced;
    opt.configure = [](AppState& s) { s.current_step = Step::PoseShape; };
    const GuiResult r = run_gui(opt);
    EXPECT_TRUE(r.body_loaded);
    EXPECT_EQ(r.frame_ms.size(), 8u);
    return r;
  };
  const GuiResult paced = run(true);
  EXPECT_GE(paced.paced_waits, 4) << "the paced loop did not wait between frames";
  double wall = 0;
  for (size_t i = 1; i < paced.frame_ms.size(); ++i) wall += paced.frame_ms[i];
  EXPECT_GE(wall, 4 * 25.0 * 0.95);  // at least the waits at the shorter (background) period
  EXPECT_EQ(run(false).paced_waits, 0);
}

// A frame that would show the same pixels is not drawn (the window keeps the last one); the
// loop still runs every frame (input, jobs). Anything that changes the picture draws the frame,
// and the last frame of a screenshot run is always drawn.
TEST(Gui, UnchangedFramesAreNotRedrawn) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  auto run = [](bool skip, std::function<void(AppState&, int)> on_frame, GuiResult* out) {
    GuiOptions opt = pd::ui::testing::window_options(12, 900, 600);
    opt.skip_unchanged = skip;
    opt.configure = [](AppState& s) { s.current_step = Step::PoseShape; };  // Pose & Shape: the body, no photo
    opt.on_frame = std::move(on_frame);
    pd::render::RgbaImage shot;
    opt.on_screenshot = [&](const pd::render::RgbaImage& img) { shot = img; };
    *out = run_gui(opt);
    EXPECT_TRUE(out->body_loaded);
    EXPECT_EQ(out->frame_ms.size(), 12u);
    EXPECT_EQ(out->rendered.size(), 12u);
    return shot;
  };
  GuiResult still_r, all_r, turned_r;
  const pd::render::RgbaImage still = run(true, nullptr, &still_r);
  EXPECT_LE(still_r.rendered_frames(), 4) << "a still window was redrawn every frame";
  ASSERT_FALSE(still_r.rendered.empty());
  EXPECT_EQ(still_r.rendered.back(), 1) << "the screenshot frame must be drawn";
  const pd::render::RgbaImage all = run(false, nullptr, &all_r);
  EXPECT_EQ(all_r.rendered_frames(), 12);
  ASSERT_EQ(still.rgba.size(), all.rgba.size());
  const int x0 = still.width * 3 / 10, x1 = still.width * 11 / 20, y0 = still.height / 10, y1 = still.height * 9 / 10;
  EXPECT_LT(pd::ui::testing::changed_fraction(still, all, x0, y0, x1, y1, 1), 1e-4);
  // The camera turning every frame changes the picture: every frame is drawn.
  run(true, [](AppState& s, int) { s.camera.yaw_deg += 7.0f; }, &turned_r);
  EXPECT_EQ(turned_r.rendered_frames(), 12);
}
}  // namespace
