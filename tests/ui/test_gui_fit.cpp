// The Fit (Input step) in the real GUI loop: body fit then outfit fit of the bundled
// sample as a background job; the body and the outfit cloud update while it runs, the UI
// keeps drawing, the session opens at the end; cancel stops it cleanly.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>

#include "tests/ui/gui_test_util.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/viewport.h"

namespace fs = std::filesystem;
using namespace pd::ui;
using pd::ui::testing::have_display;
using pd::ui::testing::window_options;

using pd::ui::testing::TempDir;


TEST(GuiFit, FitsTheSampleLiveAndOpensTheSession) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("pd_gui_fit");
  // A short outfit schedule keeps the test fast (the full one takes about a minute).
  std::ofstream(tmp.dir / "short.json") << R"({"starts": 2, "coarse_iterations": 8, "refine_iterations": 8, "eval_every": 4})";
  GuiOptions opt;
  opt.frames = 6000 * pd::ui::testing::kFrameBudgetScale;  // ends early (quit) once the session is open
  opt.width = 1000;
  opt.height = 700;
  opt.screenshot_path = pd::ui::testing::screenshot_path("gui_fit.png");
  opt.configure = [&](AppState& s) {
    s.current_step = Step::Input;  // fit + session
    s.fit.outfit_config = (tmp.dir / "short.json").string();
    s.fit.out_dir = (tmp.dir / "session").string();
  };
  long clouds_while_running = 0, body_updates_while_running = 0, photo_frames_while_running = 0;
  unsigned long last_points = 0, last_pose = 0;
  std::vector<double> frame_ms_while_running;
  std::chrono::steady_clock::time_point t_prev;
  opt.on_frame = [&](AppState& s, int i) {
    const auto now = std::chrono::steady_clock::now();
    if (i == 0) {
      start_fit(s);
      last_points = s.outfit.points_version;
      last_pose = s.pose_version;
    } else if (fit_running(s)) {
      frame_ms_while_running.push_back(std::chrono::duration<double, std::milli>(now - t_prev).count());
      clouds_while_running += s.outfit.points_version != last_points;
      // The Input step shows the photo through the working camera during the whole fit.
      photo_frames_while_running += Viewport::image_view(s) && s.overlays.image_width == 600 && s.overlays.show_image;
      body_updates_while_running += s.pose_version != last_pose;
      last_points = s.outfit.points_version;
      last_pose = s.pose_version;
    } else if (!s.session.dir.empty() || !s.modal_message.empty()) {
      s.quit = true;
    }
    t_prev = now;
  };
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    checked = true;
    ASSERT_TRUE(s.modal_message.empty()) << s.modal_message;
    EXPECT_EQ(s.fit.job.state(), pd::Job::State::Done);
    EXPECT_EQ(s.session.dir, (tmp.dir / "session").string());
    EXPECT_TRUE(fs::exists(tmp.dir / "session" / "session.json"));
    EXPECT_GE(clouds_while_running, 8) << "the outfit cloud did not update while fitting";
    EXPECT_EQ(photo_frames_while_running, long(frame_ms_while_running.size())) << "the photo was not shown while fitting";
    EXPECT_GE(body_updates_while_running, 1) << "the body did not follow the body fit";
    EXPECT_GE(s.fit.outfit_loss.size(), 16u);
    EXPECT_FALSE(s.fit.body_loss.empty());
    EXPECT_EQ(s.outfit.code.size(), 8u);
    EXPECT_EQ(v.scene().outfit.size(), 8192u);
    EXPECT_FALSE(v.scene().backdrop.empty());  // the fitted session's photo
    ASSERT_FALSE(frame_ms_while_running.empty());
    std::vector<double> sorted = frame_ms_while_running;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    std::printf("fit: %zu frames while fitting, median %.1f ms (%.0f fps), %ld clouds shown, %.1f outfit updates/s\n",
                sorted.size(), median, 1000.0 / median, clouds_while_running, s.fit.outfit_updates_per_s);
    EXPECT_LT(median, 100.0) << "the UI is blocked by the fit";
  };
  run_gui(opt);
  EXPECT_TRUE(checked);
}

TEST(GuiFit, CancelStopsTheFitAndKeepsTheApp) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  // A ceiling (the loop quits once the cancelled fit has reported), 10x under ASan like the other
  // fit test's: there the body fit alone took the 3000 frames (89 s at 33 fps).
  GuiOptions opt = window_options(3000 * pd::ui::testing::kFrameBudgetScale, 900, 640);
  TempDir tmp("pd_gui_fit_cancel");
  opt.configure = [&](AppState& s) { s.fit.out_dir = (tmp.dir / "session").string(); };
  bool cancelled = false;
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) start_fit(s);
    if (!cancelled && s.fit.outfit_updates > 0) {  // cancel during the outfit fit
      cancel_fit(s);
      cancelled = true;
    }
    if (cancelled && !fit_running(s) && s.fit.reported) s.quit = true;
  };
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport&) {
    checked = true;
    EXPECT_TRUE(cancelled);
    EXPECT_EQ(s.fit.job.state(), pd::Job::State::Cancelled);
    EXPECT_TRUE(s.modal_message.empty()) << s.modal_message;
    EXPECT_FALSE(fs::exists(tmp.dir / "session" / "session.json"));
    EXPECT_TRUE(s.session.dir.empty());
    // A second bad start is a clean error: the mask is missing.
    s.fit.mask = (tmp.dir / "missing_mask.png").string();
    EXPECT_FALSE(guarded(s, "Starting the fit", [&] { start_fit(s); }));
    EXPECT_NE(s.modal_message.find("missing_mask.png"), std::string::npos) << s.modal_message;
  };
  const GuiResult r = run_gui(opt);
  EXPECT_TRUE(checked);
  EXPECT_TRUE(r.body_loaded);
}
