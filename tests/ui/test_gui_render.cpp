// The Render step and the live neural render in the real GUI loop: a turntable video rendered as a
// job whose frames the UI thread draws with the viewport's layers, read back with its frame count
// and size; a cancelled render leaving no file; an appearance file (made here from the shipped
// renderer prior) shown neurally in the viewport, sharpened once the view stops, and a still
// rendered from it.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/appearance/neural_look.h"
#include "core/io/image.h"
#include "core/util/error.h"
#include "tests/ui/gui_test_util.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/panels.h"
#include "ui/viewport.h"

namespace fs = std::filesystem;
using namespace pd::ui;
using pd::ui::testing::have_display;
using pd::ui::testing::window_options;

TEST(GuiRender, TheRenderStepWritesATurntableVideoAsAJob) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("pd_gui_render");
  const std::string out = (tmp.dir / "turn.mp4").string();
  GuiOptions opt = window_options(400, 1000, 700);
  opt.configure = [&](AppState& s) {
    s.current_step = Step::Render;
    s.render.kind = 1;
    s.render.width = 96;
    s.render.height = 64;
    s.render.frames = 6;
    s.render.fps = 12;
    s.render.out = out;
  };
  bool started = false, saw_progress = false;
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) {
      EXPECT_TRUE(workflow_step(Step::Render).draw);
      start_render(s);
      started = true;
      EXPECT_THROW(start_render(s), pd::Error);  // one render at a time
      return;
    }
    if (render_running(s) && s.render.job.progress().step > 0) saw_progress = true;
    if (!render_running(s) && s.render.reported) s.quit = true;
  };
  std::string summary, modal;
  StepState state = StepState::NotStarted;
  opt.on_exit = [&](AppState& s, Viewport&) {
    summary = s.render.last_summary;
    modal = s.modal_message;
    state = s.steps[Step::Render];
  };
  run_gui(opt);
  ASSERT_TRUE(started);
  EXPECT_TRUE(modal.empty()) << modal;
  EXPECT_EQ(state, StepState::Done);
  EXPECT_TRUE(saw_progress);
  EXPECT_NE(summary.find("6 frame(s) 96x64"), std::string::npos) << summary;
  ASSERT_EQ(pd::video_frame_count(out), 6);
  const pd::ImageU8 f0 = pd::read_video_frame(out, 0), f3 = pd::read_video_frame(out, 3);
  EXPECT_EQ(f0.width, 96);
  EXPECT_EQ(f0.height, 64);
  // The body is drawn (not only the background) and the camera turned between frames 0 and 3.
  double d = 0;
  int spread = 0;
  for (size_t i = 0; i < f0.data.size(); ++i) {
    d += std::abs(int(f0.data[i]) - int(f3.data[i]));
    spread = std::max(spread, std::abs(int(f0.data[i]) - int(f0.data[0])));
  }
  EXPECT_GT(spread, 60);
  EXPECT_GT(d / f0.data.size(), 1.0);
}

TEST(GuiRender, ACancelledRenderLeavesNoFile) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("pd_gui_render_cancel");
  const std::string out = (tmp.dir / "long.mp4").string();
  GuiOptions opt = window_options(200, 900, 600);
  opt.configure = [&](AppState& s) {
    s.current_step = Step::Render;
    s.render.kind = 2;
    s.render.sequence = "walk,sit,squat";
    s.render.width = s.render.height = 64;
    s.render.frames = 600;
    s.render.out = out;
  };
  int cancel_at = -1;
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) start_render(s);
    if (cancel_at < 0 && s.render.job.progress().step >= 2) {
      cancel_at = i;
      s.render.job.cancel();
    }
    if (cancel_at >= 0 && !render_running(s) && s.render.reported) s.quit = true;
  };
  std::string summary;
  opt.on_exit = [&](AppState& s, Viewport&) { summary = s.render.last_summary; };
  run_gui(opt);
  EXPECT_GE(cancel_at, 0);
  EXPECT_NE(summary.find("cancelled"), std::string::npos) << summary;
  EXPECT_FALSE(fs::exists(out));
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(tmp.dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 0u);
}

TEST(GuiRender, AnAppearanceIsRenderedNeurallyInTheViewportAndSharpensWhenStill) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("pd_gui_neural");
  const std::string look = (tmp.dir / "look.pt").string();
  pd::write_prior_appearance(look, 3);
  const std::string still = (tmp.dir / "still.png").string();
  GuiOptions opt = window_options(900, 1100, 760);
  opt.screenshot_path = pd::ui::testing::screenshot_path("neural_viewport.png");
  opt.configure = [&](AppState& s) {
    s.current_step = Step::Render;
    s.neural.outfit_only = false;  // the whole rendered person
    open_appearance(s, look);
    s.render.kind = 0;
    s.render.width = 160;
    s.render.height = 120;
    s.render.out = still;
  };
  int first_image = -1, sharp = -1, moved_at = -1;
  int interactive_side = 0, sharp_side = 0;
  bool rendered = false;
  opt.on_frame = [&](AppState& s, int i) {
    NeuralView& n = s.neural;
    if (first_image < 0 && !n.image.empty()) {
      first_image = i;
      // Move the pose: the next renders are interactive (smaller), then a sharp one follows.
      apply_preset(s, "walk");
      moved_at = i;
    }
    if (moved_at >= 0 && !n.image.empty() && !n.image_full && interactive_side == 0 && n.last_request > 1)
      interactive_side = std::max(n.image_camera.width, n.image_camera.height);
    if (moved_at >= 0 && sharp < 0 && n.image_full && i > moved_at + 2) {
      sharp = i;
      sharp_side = std::max(n.image_camera.width, n.image_camera.height);
      start_render(s);  // a still through the neural render
      rendered = true;
    }
    if (rendered && !render_running(s) && s.render.reported) s.quit = true;
  };
  bool layer_visible = false;
  std::string status, summary, modal;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    layer_visible = v.scene().neural.visible && !v.scene().outfit.visible;
    status = neural_status(s);
    summary = s.render.last_summary;
    modal = s.modal_message;
  };
  run_gui(opt);
  EXPECT_TRUE(modal.empty()) << modal;
  ASSERT_GE(first_image, 0) << "no neural image arrived";
  ASSERT_GE(sharp, 0) << "no sharp render after the pose stopped";
  EXPECT_TRUE(layer_visible);
  EXPECT_NE(status.find("neural"), std::string::npos) << status;
  EXPECT_GT(sharp_side, 256);  // the viewport's size, not the interactive one
  if (interactive_side > 0) {
    EXPECT_LT(interactive_side, sharp_side);
  }
  EXPECT_NE(summary.find("neural"), std::string::npos) << summary;
  const pd::ImageU8 img = pd::load_image(still);
  EXPECT_EQ(img.width, 160);
  EXPECT_EQ(img.height, 120);
}
