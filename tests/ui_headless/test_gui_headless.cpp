// The real GUI frame loop on EGL headless (GuiOptions::headless: EGL surfaceless, an offscreen
// framebuffer, ImGui without a platform backend): no X display needed. Its own binary: the GLFW
// tests (tests/ui/) use GLX, and GLVND may hang switching from EGL to GLX in one process.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/io/image_io.h"
#include "core/util/error.h"
#include "render/image.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/viewport.h"

using namespace pd::ui;

namespace {
// Fraction of pixels in [x0,x1) x [y0,y1) farther than 30 (max over RGB) from `ref`.
double distinct_fraction(const pd::render::RgbaImage& img, int x0, int y0, int x1, int y1, const uint8_t ref[3]) {
  long n = 0, distinct = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const uint8_t* p = img.at(x, y);
      int d = 0;
      for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(p[c]) - int(ref[c])));
      distinct += d > 30;
      ++n;
    }
  return n ? double(distinct) / n : 0.0;
}
}  // namespace

TEST(GuiHeadless, FrameLoopDrawsPanelsAndTheBodyWithoutX) {
  pd::render::RgbaImage shot;
  GuiOptions opt;
  opt.headless = true;
  opt.frames = 4;
  opt.width = 1000;
  opt.height = 700;
  opt.configure = [](AppState& s) {
    s.current_step = Step::PoseShape;       // the body, no photo
    s.view.background = {0.0f, 0.4f, 0.0f};  // green viewport: neither the dark panels nor the light body
    s.view.show_points = false;
  };
  opt.on_screenshot = [&](const pd::render::RgbaImage& img) { shot = img; };
  bool exited = false;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    exited = true;
    EXPECT_TRUE(v.scene().body.visible);
    EXPECT_FALSE(v.frame_cache().enabled) << "no framebuffer 0 to blit a kept frame to";
    EXPECT_EQ(s.current_step, Step::PoseShape);
  };
  const GuiResult r = run_gui(opt);
  ASSERT_TRUE(exited);
  ASSERT_TRUE(r.body_loaded);
  EXPECT_EQ(r.frame_ms.size(), 4u);
  EXPECT_EQ(r.rendered_frames(), 4);
  EXPECT_EQ(r.framebuffer_width, 1000);
  EXPECT_EQ(r.framebuffer_height, 700);
  ASSERT_EQ(shot.width, 1000);
  ASSERT_EQ(shot.height, 700);

  const uint8_t green[3] = {0, 102, 0};
  // Left panel (workflow, x < 220) and right panel (controls, x > 1000 - 350): the dark
  // panel background with text, not the green viewport.
  EXPECT_GT(distinct_fraction(shot, 5, 60, 200, 600, green), 0.9);
  EXPECT_GT(distinct_fraction(shot, 680, 60, 995, 600, green), 0.9);
  // Text makes the left panel non-uniform: some pixels differ from its background.
  const uint8_t* bg = shot.at(100, 650);
  const uint8_t panel_bg[3] = {bg[0], bg[1], bg[2]};
  EXPECT_GT(distinct_fraction(shot, 5, 30, 215, 400, panel_bg), 0.005) << "no text in the step list";
  // Centre viewport: green background with the light body in the middle.
  const double centre = distinct_fraction(shot, 230, 40, 640, 660, green);
  EXPECT_GT(centre, 0.04) << "no body in the viewport";
  EXPECT_LT(centre, 0.6) << "viewport not showing the background";
  EXPECT_GT(distinct_fraction(shot, 415, 230, 455, 320, green), 0.8) << "no torso in the middle of the viewport";
}

TEST(GuiHeadless, NeedsAFrameCount) {
  GuiOptions opt;
  opt.headless = true;
  opt.frames = 0;  // would run forever: nothing can close a headless loop
  EXPECT_THROW(run_gui(opt), pd::Error);
}

TEST(GuiHeadless, OffscreenRenderAndViewSaveKeepDrawingIntoTheFrameTarget) {
  const std::string dir = ::testing::TempDir();
  const std::string view_png = dir + "/pd_headless_view.png", render_png = dir + "/pd_headless_render.png";
  std::remove(view_png.c_str());
  std::remove(render_png.c_str());
  pd::render::RgbaImage shot;
  GuiOptions opt;
  opt.headless = true;
  opt.frames = 3;
  opt.width = 800;
  opt.height = 600;
  opt.configure = [](AppState& s) {
    s.current_step = Step::PoseShape;
    s.view.background = {0.0f, 0.4f, 0.0f};
  };
  // The last frame saves the viewport and renders the view offscreen, then is read back.
  opt.on_frame = [&](AppState& s, int i) {
    if (i != 2) return;
    s.save_view_path = view_png;
    s.render_request = {render_png, 160, 120};
  };
  opt.on_screenshot = [&](const pd::render::RgbaImage& img) { shot = img; };
  const GuiResult r = run_gui(opt);
  ASSERT_TRUE(r.body_loaded);
  const pd::ImageU8 render = pd::load_image(render_png);
  EXPECT_EQ(render.width, 160);
  EXPECT_EQ(render.height, 120);
  // The saved view: the viewport's pixels, green around the light body.
  const pd::ImageU8 view = pd::load_image(view_png);
  ASSERT_GT(view.width, 100);
  ASSERT_EQ(view.channels, 3);
  long green_px = 0;
  for (size_t i = 0; i + 2 < view.data.size(); i += 3)
    green_px += view.data[i] < 30 && view.data[i + 1] > 80 && view.data[i + 1] < 125 && view.data[i + 2] < 30;
  const double green_fraction = double(green_px) / (double(view.width) * view.height);
  EXPECT_GT(green_fraction, 0.4) << "the saved view is not the viewport";
  EXPECT_LT(green_fraction, 0.96) << "no body in the saved view";
  // ImGui drew the panels' widgets after the offscreen render: the frame target was bound again
  // (their backgrounds are cleared before the viewport, so the widgets tell).
  ASSERT_EQ(shot.width, 800);
  const uint8_t* bg = shot.at(100, 540);  // the step list's empty lower part
  const uint8_t panel_bg[3] = {bg[0], bg[1], bg[2]};
  EXPECT_GT(distinct_fraction(shot, 530, 40, 795, 400, panel_bg), 0.05) << "no widgets after the offscreen render";
}
