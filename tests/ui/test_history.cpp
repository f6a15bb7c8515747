// One undo/redo history over pose, shape, outfit code, mask and keypoints (ui/history.h), the
// autosave of the UI state, and a relaunch after SIGKILL reopening the autosaved state.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/util/files.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"
#include "ui/app_state.h"
#include "ui/history.h"
#include "ui/ui_state_file.h"

using namespace pd::ui;

namespace {

// An AppState with an outfit code, a mask and one person's keypoints, history started.
void setup(AppState& s) {
  s.outfit.code = {0.1f, 0.2f, 0, 0, 0, 0, 0, 0};
  s.mask_edit.mask.width = 4;
  s.mask_edit.mask.height = 3;
  s.mask_edit.mask.data.assign(12, 0);
  s.keypoints_edit.people.resize(1);
  s.keypoints_edit.people[0].points[1] = {50, 60, 0.9f};
  track_edits(s, false);
}

}  // namespace

TEST(EditHistory, UndoAndRedoRestoreEachKindOfEditExactly) {
  AppState s;
  setup(s);
  const EditDoc d0 = current_doc(s);
  // 1. pose, 2. shape, 3. outfit code, 4. mask stroke, 5. keypoint drag: one step each.
  s.params.pose[3 * 18 + 2] = 0.7f;
  track_edits(s, false);
  const EditDoc d1 = current_doc(s);
  s.params.betas[0] = 1.5f;
  track_edits(s, false);
  const EditDoc d2 = current_doc(s);
  set_outfit_code(s, {0.5f, -0.3f, 0, 0, 0, 0, 0, 0.2f});
  track_edits(s, false);
  const EditDoc d3 = current_doc(s);
  s.mask_edit.mask.data[5] = 1;
  track_edits(s, false);
  const EditDoc d4 = current_doc(s);
  s.keypoints_edit.people[0].points[1] = {55, 61, 0.9f};
  track_edits(s, false);
  const EditDoc d5 = current_doc(s);
  EXPECT_EQ(s.history.undo.size(), 5u);
  track_edits(s, false);  // no change, no step
  EXPECT_EQ(s.history.undo.size(), 5u);

  const EditDoc* expect[] = {&d4, &d3, &d2, &d1, &d0};
  for (const EditDoc* e : expect) {
    ASSERT_TRUE(undo_edit(s));
    EXPECT_TRUE(same_doc(current_doc(s), *e));
    track_edits(s, false);  // an undo is not recorded as a new edit
  }
  EXPECT_FALSE(undo_edit(s));
  EXPECT_EQ(s.params.pose[3 * 18 + 2], 0.0f);
  EXPECT_EQ(s.mask_edit.mask.data[5], 0);
  EXPECT_EQ(s.keypoints_edit.people[0].points[1].x, 50.0f);
  const EditDoc* again[] = {&d1, &d2, &d3, &d4, &d5};
  for (const EditDoc* e : again) {
    ASSERT_TRUE(redo_edit(s));
    EXPECT_TRUE(same_doc(current_doc(s), *e));
  }
  EXPECT_FALSE(redo_edit(s));
  // A new edit after an undo drops the redo steps.
  ASSERT_TRUE(undo_edit(s));
  s.params.betas[1] = -1.0f;
  track_edits(s, false);
  EXPECT_FALSE(can_redo(s));
}

TEST(EditHistory, AnEditInProgressIsOneStepWhenItEnds) {
  AppState s;
  setup(s);
  for (int i = 1; i <= 20; ++i) {  // a slider dragged over 20 frames
    s.params.pose[3 * 16 + 2] = 0.05f * i;
    track_edits(s, true);
  }
  EXPECT_EQ(s.history.undo.size(), 0u);
  track_edits(s, false);  // released
  EXPECT_EQ(s.history.undo.size(), 1u);
  ASSERT_TRUE(undo_edit(s));
  EXPECT_EQ(s.params.pose[3 * 16 + 2], 0.0f);
  // A model (re)load that sets a code of another length is not an edit.
  AppState t;
  track_edits(t, false);
  t.outfit.code.assign(8, 0.25f);
  track_edits(t, false);
  EXPECT_FALSE(can_undo(t));
}

TEST(Autosave, WritesTheStateWhenItChangedAtMostOncePerPeriod) {
  TempDir tmp("autosave");
  AppState s;
  s.state_file = (tmp.dir / "ui_state.json").string();
  EXPECT_TRUE(autosave_state(s, 100.0));
  EXPECT_FALSE(autosave_state(s, 100.5));            // within the period
  EXPECT_FALSE(autosave_state(s, 100.0 + kAutosavePeriodS + 0.1));  // unchanged
  s.params.pose[3 * 1] = 0.4f;
  EXPECT_FALSE(autosave_state(s, 100.0 + kAutosavePeriodS + 0.2));  // changed, but within the period again
  EXPECT_TRUE(autosave_state(s, 100.0 + 3 * kAutosavePeriodS));
  AppState back;
  back.state_file = s.state_file;
  load_state(back);
  EXPECT_FLOAT_EQ(back.params.pose[3 * 1], 0.4f);
}

TEST(Autosave, ARelaunchAfterSigkillReopensTheAutosavedState) {
  TempDir tmp("autosave_kill");
  const std::filesystem::path state = tmp.dir / "pointdrape" / "ui_state.json";
  // A headless app posed "walk" from the command line, left running (no clean exit, so only
  // the autosave can have written the state).
  const std::string pidfile = (tmp.dir / "pid").string();
  const std::string cmd = "XDG_STATE_HOME='" + tmp.dir.string() + "' " + PD_TEST_BINARY +
                          " --headless --frames 100000000 --window 320x240 --pose walk > '" +
                          (tmp.dir / "log").string() + "' 2>&1 & echo $! > '" + pidfile + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  pid_t pid = 0;
  std::ifstream(pidfile) >> pid;
  ASSERT_GT(pid, 0);
  const pd::BodyParams walk = pd::pose_preset("walk");
  bool saved_walk = false;
  for (int i = 0; i < 600 && !saved_walk; ++i) {  // up to 60 s on a loaded machine
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::error_code ec;
    if (!std::filesystem::exists(state, ec)) continue;
    try {
      const nlohmann::json j = nlohmann::json::parse(pd::read_file(state.string()));
      saved_walk = j.contains("pose") && j["pose"].get<std::vector<float>>() ==
                                             std::vector<float>(walk.pose.begin(), walk.pose.end());
    } catch (const std::exception&) {
      // an atomic write never leaves a partial file; a parse error would fail below
    }
  }
  ::kill(pid, SIGKILL);
  int status_rc = 0;
  pd_test::run_shell("while kill -0 " + std::to_string(pid) + " 2>/dev/null; do sleep 0.1; done", &status_rc);
  ASSERT_TRUE(saved_walk) << "no autosave with the walk pose; log:\n" << pd::read_file((tmp.dir / "log").string());
  // Relaunch (the state loader the app runs at start): the walk pose is back.
  AppState s;
  s.state_file = state.string();
  load_state(s);
  EXPECT_EQ(s.params.pose, walk.pose);
  EXPECT_EQ(s.preset, "walk");
}

TEST(Autosave, UnsavedMaskAndKeypointEditsComeBackForTheSamePhotoOnly) {
  TempDir tmp("autosave_edits");
  AppState s;
  s.state_file = (tmp.dir / "ui_state.json").string();
  s.photo.source = (tmp.dir / "photo.png").string();
  s.photo.width = 6;
  s.photo.height = 4;
  s.mask_edit.mask.width = 6;
  s.mask_edit.mask.height = 4;
  s.mask_edit.mask.data.assign(24, 0);
  s.mask_edit.mask.data[7] = s.mask_edit.mask.data[8] = 1;
  s.mask_edit.mask_edited = true;
  s.keypoints_edit.people.resize(2);
  s.keypoints_edit.people[1].points[4] = {3.5f, 2.25f, 0.8f};
  s.keypoints_edit.person = 1;
  s.keypoints_edit.keypoints_edited = true;
  ASSERT_TRUE(autosave_state(s, 10.0));
  EXPECT_TRUE(std::filesystem::is_regular_file(tmp.dir / "recovery" / "recovery.json"));

  AppState back;  // the relaunch, after its photo inputs were imported
  back.state_file = s.state_file;
  back.photo.source = s.photo.source;
  back.photo.width = 6;
  back.photo.height = 4;
  ASSERT_TRUE(restore_recovered_edits(back));
  EXPECT_EQ(back.mask_edit.mask.data, s.mask_edit.mask.data);
  EXPECT_TRUE(back.mask_edit.mask_edited);
  ASSERT_EQ(back.keypoints_edit.people.size(), 2u);
  EXPECT_EQ(back.keypoints_edit.person, 1);
  EXPECT_FLOAT_EQ(back.keypoints_edit.people[1].points[4].x, 3.5f);
  EXPECT_FLOAT_EQ(back.keypoints_edit.people[1].points[4].confidence, 0.8f);

  AppState other;  // another photo: nothing restored
  other.state_file = s.state_file;
  other.photo.source = (tmp.dir / "another.png").string();
  other.photo.width = 6;
  other.photo.height = 4;
  EXPECT_FALSE(restore_recovered_edits(other));
  EXPECT_TRUE(other.mask_edit.mask.empty());

  // The edits saved (no longer edited): the recovery is removed at the next autosave.
  s.mask_edit.mask_edited = false;
  s.keypoints_edit.keypoints_edited = false;
  autosave_state(s, 10.0 + 2 * kAutosavePeriodS);
  EXPECT_FALSE(std::filesystem::exists(tmp.dir / "recovery" / "recovery.json"));
  EXPECT_FALSE(restore_recovered_edits(back));
}
