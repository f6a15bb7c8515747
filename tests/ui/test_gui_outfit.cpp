// The Outfit step in the real GUI loop: code sliders re-drape live on the posed body
// through the background worker; a model that fails to load leaves the app usable.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include <nlohmann/json.hpp>

#include "render/scene.h"
#include "tests/ui/gui_test_util.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/viewport.h"

using namespace pd::ui;
using pd::ui::testing::have_display;
using pd::ui::testing::max_abs_diff;
using pd::ui::testing::window_options;



TEST(GuiOutfit, CodeChangesRedrapeLiveOnTheWorker) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  // 80 frames of slider drag, then frames for the last drape to land (it must, by the end).
  const int drag_frames = 80;
  const int frames = drag_frames + 80 * pd::ui::testing::kFrameBudgetScale;
  std::vector<float> first_points, first_code, final_code;
  GuiOptions opt = window_options(frames, 1100, 760);
  opt.screenshot_path = pd::ui::testing::screenshot_path("gui_outfit.png");
  opt.configure = [](AppState& s) {
    s.current_step = Step::Outfit;
    s.view.show_outfit = true;
    s.outfit.allow_other_body = true;  // independent of whether assets/models matches assets/body
    s.outfit.code = {0.3f, -0.2f, 0.1f, 0.0f, 0.2f, -0.1f, 0.0f, 0.1f};
  };
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) {  // frames count once the first drape arrived
      first_points = s.outfit.points;
      first_code = s.outfit.code;
    }
    if (i < drag_frames) {  // "drag" slider z0 from -0.9 to 0.9, one new value per frame
      std::vector<float> c = s.outfit.code;
      c[0] = -0.9f + 1.8f * i / drag_frames;
      set_outfit_code(s, c);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));  // the drag lasts >= 0.4 s however fast frames are
    } else if (i == drag_frames) {
      // Release the slider on a training outfit (a dress when the model has one), else a hand-set code.
      const auto& classes = s.outfit.model.training_classes;
      const auto dress = std::find(classes.begin(), classes.end(), "dress");
      if (dress != classes.end()) {
        select_training_outfit(s, static_cast<int>(dress - classes.begin()));
      } else {
        std::vector<float> c = first_code;
        c[3] = 0.8f;
        c[5] = -0.6f;
        set_outfit_code(s, c);
      }
      final_code = s.outfit.code;
    } else if (s.drape_worker.busy()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // let the last drape land
    }
  };
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    checked = true;
    ASSERT_EQ(s.outfit.model.status, DrapeModelInfo::Status::Ready) << s.outfit.model.error;
    ASSERT_EQ(first_points.size(), 8192u * 3) << "no drape before the first counted frame";
    EXPECT_FALSE(s.drape_worker.busy()) << "the last drape did not finish";
    ASSERT_EQ(s.outfit.points.size(), 8192u * 3);
    EXPECT_EQ(s.outfit.code, final_code);
    // The point layer holds the latest drape, and it moved with the code.
    EXPECT_EQ(v.scene().outfit.size(), 8192u);
    EXPECT_EQ(v.scene().outfit.position_buffer().bytes(), 8192u * 3 * sizeof(float));
    EXPECT_TRUE(v.scene().outfit.visible);
    EXPECT_GT(max_abs_diff(first_points, s.outfit.points), 1e-3) << "the cloud did not change with the code";
    // It is the network's answer for the final code on this posed body.
    const auto d = s.drape_worker.draper();
    ASSERT_TRUE(d);
    const std::vector<float> direct = d->drape(final_code, s.drape_points, {s.params.pose[0], s.params.pose[1], s.params.pose[2]});
    EXPECT_LT(max_abs_diff(direct, s.outfit.points), 1e-4);
    // Measured rates.
    EXPECT_GT(s.outfit.last_drape_ms, 0.0);
    EXPECT_GT(s.outfit.sustained_drapes_per_s, 0.0);
    EXPECT_GE(s.drape_worker.completed(), 3u);
    std::printf("outfit panel: %lu drapes (%lu superseded), last %.1f ms, sustained %.1f drapes/s, frame %.1f ms\n",
                s.drape_worker.completed(), s.drape_worker.superseded(), s.outfit.last_drape_ms,
                s.outfit.sustained_drapes_per_s, s.frame_ms);
  };
  const GuiResult r = run_gui(opt);
  EXPECT_TRUE(checked);
  EXPECT_TRUE(r.body_loaded);
  EXPECT_EQ(r.frame_ms.size(), size_t(frames));
}

TEST(GuiOutfit, PoseChangeRedrapesTheSameCode) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  std::vector<float> before;
  GuiOptions opt = window_options(60, 900, 640);
  opt.configure = [](AppState& s) { s.outfit.allow_other_body = true; };
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) {
      before = s.outfit.points;
      set_joint_euler(s, 1, {-40.0f, 0.0f, 0.0f});  // left hip forward: the left leg moves
      set_joint_euler(s, 16, {0.0f, 0.0f, -50.0f});  // left shoulder down
    } else if (s.drape_worker.busy()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  };
  opt.on_exit = [&](AppState& s, Viewport&) {
    ASSERT_EQ(before.size(), 8192u * 3);
    ASSERT_EQ(s.outfit.points.size(), 8192u * 3);
    EXPECT_FALSE(s.drape_worker.busy());
    EXPECT_GT(max_abs_diff(before, s.outfit.points), 0.02) << "the outfit did not follow the pose";
    const auto d = s.drape_worker.draper();
    ASSERT_TRUE(d);
    EXPECT_LT(max_abs_diff(d->drape(s.outfit.code, s.drape_points, {0, 0, 0}), s.outfit.points), 1e-4);
  };
  run_gui(opt);
}

TEST(GuiOutfit, MissingModelShowsTheErrorAndTheAppStaysUsable) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  GuiOptions opt = window_options(5, 900, 640);
  opt.configure = [](AppState& s) {
    s.current_step = Step::Outfit;
    s.outfit.model_path = "/nonexistent/pd_model.pt";
  };
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    checked = true;
    EXPECT_EQ(s.outfit.model.status, DrapeModelInfo::Status::Failed);
    EXPECT_NE(s.outfit.error.find("/nonexistent/pd_model.pt"), std::string::npos) << s.outfit.error;
    EXPECT_TRUE(s.outfit.points.empty());
    EXPECT_EQ(v.scene().outfit.size(), 0u);
    EXPECT_TRUE(s.modal_message.empty()) << "a missing model is shown in the panel, not as a blocking modal";
    // Still usable: random outfit is a clean error, the body poses.
    EXPECT_FALSE(guarded(s, "Random outfit", [&] { random_outfit(s); }));
    EXPECT_NE(s.modal_message.find("none loaded"), std::string::npos) << s.modal_message;
  };
  const GuiResult r = run_gui(opt);
  EXPECT_TRUE(checked);
  EXPECT_TRUE(r.body_loaded);
  EXPECT_EQ(r.points, 8192);
  EXPECT_EQ(r.frame_ms.size(), 5u);
}

TEST(GuiOutfit, BenchOutfitPanelMeasuresDrapesWhileASliderMoves) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  const auto j = nlohmann::json::parse(bench_outfit_panel_json(800, 600, 60, 5, /*any_body=*/true, /*fps_cap=*/60));
  EXPECT_EQ(j.at("benchmark"), "outfit-panel");
  EXPECT_EQ(j.at("frames").get<int>(), 60);
  // Every frame moved the slider: each request was either draped or coalesced into a later one
  // (give or take the one still running at the end and one from the warm-up). How many drapes
  // fit into the second depends on the machine's load, so only >= 1 is required.
  const long drapes = j.at("drapes").get<long>(), superseded = j.at("superseded_requests").get<long>();
  EXPECT_GE(drapes, 1);
  EXPECT_NEAR(double(drapes + superseded), 60.0, 2.0);
  EXPECT_GT(j.at("drapes_per_s").get<double>(), 0.0);
  EXPECT_GT(j.at("last_drape_ms").get<double>(), 0.0);
  EXPECT_GT(j.at("fps_median").get<double>(), 0.0);
  EXPECT_EQ(j.at("fps_cap").get<double>(), 60.0);
  // Pacing sleeps to the next 1/60 s from each frame start; timer slack can put the median a little above.
  EXPECT_LE(j.at("fps_median").get<double>(), 66.0) << "--fps-cap 60 paces the frames";
}
