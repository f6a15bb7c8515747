// GUI smoke tests: the real UI loop in a GLFW window (needs a display: the test
// command runs under xvfb-run; skipped when DISPLAY is unset).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "render/image.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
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
