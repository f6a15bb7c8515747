// Pose sequences in the real GUI loop (Pose & Shape step): a sequence file is loaded, frames are
// stepped and scrubbed and played, the body takes each frame's pose and the outfit is re-draped
// for the frame shown.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "core/body/pose_sequence.h"
#include "tests/ui/gui_test_util.h"
#include "tests/test_util.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/viewport.h"

using namespace pd::ui;
using pd::ui::testing::have_display;
using pd::ui::testing::max_abs_diff;
using pd::ui::testing::window_options;

namespace {
// What the body shows for frame `f` of `seq` with "In place" on: the frame's pose, no horizontal
// translation.
pd::BodyParams in_place(const pd::PoseSequence& seq, int f, const pd::BodyParams& shown) {
  pd::BodyParams p = shown;
  p.pose = seq.frames[f].pose;
  p.trans = {0.0f, seq.frames[f].trans[1] - seq.frames[0].trans[1], 0.0f};
  return p;
}
}  // namespace

TEST(GuiSequence, LoadingAndSteppingASequencePosesTheBodyAndRedrapesTheOutfit) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  pd::ui::testing::TempDir dir("pd_gui_sequence");
  const std::string path = (dir.dir / "walk.json").string();
  const pd::PoseSequence seq = pd::pose_sequence_preset({"walk", "arms-raised", "squat"}, 90, 30);
  pd::save_pose_sequence(path, seq);

  // A ceiling: the test quits at frame 70 once the last drape has landed (later under the
  // sanitizers, where a drape takes several frames' worth of time).
  const int frames = 70 * pd::ui::testing::kFrameBudgetScale;
  std::vector<float> verts0, verts_scrub, outfit0;
  bool pose0_ok = false, scrub_ok = false;
  int played_from = -1, played_to = -1;
  GuiOptions opt = window_options(frames, 1200, 860);
  opt.screenshot_path = pd::ui::testing::screenshot_path("pose_sequence_timeline.png");
  opt.configure = [](AppState& s) {
    s.current_step = Step::PoseShape;
    s.view.show_outfit = true;
    s.outfit.allow_other_body = true;
  };
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) {
      load_sequence(s, path);
      EXPECT_EQ(s.sequence.clock.num_frames(), 90);
      EXPECT_FALSE(s.sequence.clock.playing());
    } else if (i == 1) {  // frame 0 shown (the loop re-posed after the load)
      verts0 = s.posed.vertices;
      pose0_ok = max_abs_diff(s.body->pose(in_place(seq, 0, s.params)).vertices, verts0) < 1e-5;
    } else if (i == 2) {
      s.sequence.clock.seek(45);  // scrub (what the slider does) to the arms-raised key
    } else if (i == 3) {
      verts_scrub = s.posed.vertices;
      scrub_ok = s.sequence.shown_frame == 45 &&
                 max_abs_diff(s.body->pose(in_place(seq, 45, s.params)).vertices, verts_scrub) < 1e-5;
      s.sequence.clock.seek(0);
    } else if (i < 12) {
      if (s.drape_worker.busy()) std::this_thread::sleep_for(std::chrono::milliseconds(30));  // frame 0's drape
    } else if (i == 12) {
      outfit0 = s.outfit.points;
      played_from = s.sequence.clock.frame();
      s.sequence.clock.set_speed(4.0);
      s.sequence.clock.set_loop(false);  // a slow machine's long frames stop at the end, never wrap
      s.sequence.clock.play();
    } else if (i < 40) {
      std::this_thread::sleep_for(std::chrono::milliseconds(15));  // >= 0.4 s of playback at 4x
    } else if (i == 40) {
      s.sequence.clock.pause();
      played_to = s.sequence.clock.frame();
      s.sequence.clock.step(-1);  // the "Previous frame" button
    } else if (s.drape_worker.busy()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(30));  // let the last frame's drape land
    } else if (i >= 69) {
      s.quit = true;
    }
  };
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    checked = true;
    ASSERT_TRUE(s.body);
    EXPECT_TRUE(pose0_ok) << "frame 0 of the sequence is not the pose shown after loading";
    EXPECT_TRUE(scrub_ok) << "scrubbing to frame 45 did not pose the body as frame 45";
    EXPECT_GT(max_abs_diff(verts0, verts_scrub), 0.05) << "frames 0 and 45 look the same";
    EXPECT_EQ(played_from, 0);
    EXPECT_GT(played_to, 20) << "4x playback for >= 0.4 s moved fewer than 20 frames";
    EXPECT_EQ(s.sequence.shown_frame, played_to - 1);
    EXPECT_LT(max_abs_diff(s.body->pose(in_place(seq, played_to - 1, s.params)).vertices, s.posed.vertices), 1e-5);
    // The outfit follows: re-draped for the frame shown at the end.
    ASSERT_EQ(s.outfit.model.status, DrapeModelInfo::Status::Ready) << s.outfit.model.error;
    EXPECT_FALSE(s.drape_worker.busy());
    ASSERT_EQ(s.outfit.points.size(), 8192u * 3);
    ASSERT_EQ(outfit0.size(), 8192u * 3);
    EXPECT_GT(max_abs_diff(outfit0, s.outfit.points), 0.05) << "the outfit did not move with the body";
    const auto d = s.drape_worker.draper();
    ASSERT_TRUE(d);
    const std::vector<float> direct =
        d->drape(s.outfit.code, s.drape_points, {s.params.pose[0], s.params.pose[1], s.params.pose[2]});
    EXPECT_LT(max_abs_diff(direct, s.outfit.points), 1e-4);
    EXPECT_EQ(v.scene().outfit.size(), 8192u);
  };
  const GuiResult r = run_gui(opt);
  ASSERT_TRUE(checked);
  ASSERT_TRUE(r.body_loaded);
}

TEST(GuiSequence, ABrokenSequenceFileIsAnErrorAndKeepsTheLoadedOne) {
  AppState s;
  pd::ui::testing::TempDir dir("pd_gui_sequence_bad");
  const std::string good = (dir.dir / "good.json").string(), bad = (dir.dir / "bad.json").string();
  pd::save_pose_sequence(good, pd::pose_sequence_preset({"walk", "sit"}, 10));
  { std::ofstream(bad) << "{\"frames\": [{\"pose\": [1, 2]}]}"; }
  load_sequence(s, good);
  EXPECT_EQ(s.sequence.clock.num_frames(), 10);
  EXPECT_TRUE(s.pose_dirty);
  EXPECT_FALSE(guarded(s, "load", [&] { load_sequence(s, bad); }));
  EXPECT_TRUE(pd_test::has(s.sequence.error, bad) && pd_test::has(s.sequence.error, "frames[0].pose")) << s.sequence.error;
  EXPECT_TRUE(pd_test::has(s.modal_message, "frames[0].pose")) << s.modal_message;
  EXPECT_EQ(s.sequence.loaded_path, good);
  EXPECT_EQ(s.sequence.clock.num_frames(), 10);
  // Showing a frame sets the pose like a preset does, and the sliders follow.
  show_sequence_frame(s, 5);
  const pd::PoseSequence seq = pd::load_pose_sequence(good);
  EXPECT_EQ(s.params.pose, seq.frames[5].pose);
  EXPECT_EQ(s.preset, "");
  close_sequence(s);
  EXPECT_TRUE(s.sequence.sequence.frames.empty());
  EXPECT_FALSE(sequence_playing(s));
}
