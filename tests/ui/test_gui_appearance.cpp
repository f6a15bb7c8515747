// The Appearance step in the real GUI loop: a one-photo session (made here from a tiny synthetic
// capture) captured as a job - the trainer's render and its target shown while it runs, the
// loss and SSIM plotted - cancelled by closing the app, resumed from its checkpoint in the next
// run, finished, and the appearance opened in the viewport's neural render.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/eval/make_capture.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/core/eval/capture_test_data.h"
#include "tests/ui/gui_test_util.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/panels.h"

namespace fs = std::filesystem;
using namespace pd::ui;
using pd::ui::testing::have_display;
using pd::ui::testing::window_options;

TEST(GuiAppearance, TheAppearanceStepCapturesTheSessionAsAJobThatResumesAndShowsIt) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("pd_gui_appearance");
  const std::string dir = tmp.dir.string();
  pd::make_capture(pd_test::small_capture(dir + "/capture", "skirt", 3, 3, 96, 1, pd_test::fast_garment_config(dir)));
  const std::string session = dir + "/session";
  pd_test::photo_session_of_frame(dir + "/capture", "train/0000", session, 128);
  const std::string out = dir + "/look.pt";

  auto options = [&](const char* screenshot) {
    GuiOptions opt = window_options(30000 * pd::ui::testing::kFrameBudgetScale, 1400, 900);
    opt.configure = [&](AppState& s) {
      s.current_step = Step::Appearance;
      s.appearance.session = session;
      s.appearance.out = out;
      s.appearance.iterations = 40;
      s.appearance.size = 64;
    };
    opt.screenshot_path = pd::ui::testing::screenshot_path(screenshot);
    return opt;
  };

  // Run 1: the capture starts, shows its render beside the target and the plots; the app is closed
  // mid-capture, which cancels it and keeps the checkpoint.
  GuiOptions first = options("gui_appearance_capturing.png");
  bool saw_preview = false;
  bool started = false;
  first.on_frame = [&](AppState& s, int) {
    AppearanceRun& a = s.appearance;
    if (!started) {
      EXPECT_TRUE(workflow_step(Step::Appearance).draw);  // un-greyed
      start_appearance(s, false);
      EXPECT_THROW(start_appearance(s, false), pd::Error);  // one capture at a time
      started = true;
      return;
    }
    if (a.loss.size() >= 2 && a.iteration >= 10) {
      saw_preview = a.render.width == 64 && a.target.width == 64 && !a.ssim.empty();
      s.quit = true;
    }
    if (!appearance_running(s) && a.reported) s.quit = true;  // failed: the modal says why
  };
  std::string modal;
  first.on_exit = [&](AppState& s, Viewport&) { modal = s.modal_message; };
  run_gui(first);
  ASSERT_TRUE(modal.empty()) << modal;
  EXPECT_TRUE(saw_preview);
  ASSERT_TRUE(fs::exists(out + ".ckpt"));  // closing the app cancelled the capture, its checkpoint kept
  EXPECT_FALSE(fs::exists(out));

  // Run 2: Resume continues from the checkpoint to the end; the appearance opens in the viewport.
  GuiOptions second = options("gui_appearance_done.png");
  bool could_resume = false, resumed = false, done = false;
  int first_iteration = 0;
  second.on_frame = [&](AppState& s, int) {
    AppearanceRun& a = s.appearance;
    if (!resumed) {
      could_resume = appearance_can_resume(s);
      start_appearance(s, true);
      resumed = true;
      return;
    }
    if (first_iteration == 0 && a.iteration > 0) first_iteration = a.iteration;
    if (!done && !appearance_running(s) && a.reported) done = true;
    if (done && s.neural.info.status != NeuralLookInfo::Status::Loading &&
        (s.neural.info.status != NeuralLookInfo::Status::Ready || s.neural.image_full))
      s.quit = true;
  };
  std::string summary;
  StepState state = StepState::NotStarted;
  NeuralLookInfo::Status look = NeuralLookInfo::Status::None;
  int last_iteration = 0;
  second.on_exit = [&](AppState& s, Viewport&) {
    summary = s.appearance.last_summary;
    modal = s.modal_message;
    state = s.steps[Step::Appearance];
    look = s.neural.info.status;
    last_iteration = s.appearance.iteration;
  };
  run_gui(second);
  EXPECT_TRUE(modal.empty()) << modal;
  EXPECT_TRUE(could_resume);
  EXPECT_GT(first_iteration, 10);  // it went on from the checkpoint, not from the start
  EXPECT_EQ(state, StepState::Done);
  EXPECT_EQ(last_iteration, 40);
  EXPECT_TRUE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".ckpt"));
  EXPECT_NE(summary.find("never seen"), std::string::npos) << summary;
  EXPECT_EQ(look, NeuralLookInfo::Status::Ready);
}
