// The Export step in the real GUI loop: a session opened with --session, the export run from the
// panel's state as a Job while frames go on, the file read back; a failing export shows the error
// modal and leaves the old file as it was.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <tiny_gltf.h>

#include "core/body/body.h"
#include "core/body/pose_sequence.h"
#include "core/fit/fit_session.h"
#include "core/io/image.h"
#include "core/io/ply.h"
#include "core/util/error.h"
#include "tests/ui/gui_test_util.h"
#include "ui/app_state.h"
#include "ui/export.h"
#include "ui/gui_app.h"
#include "ui/panels.h"

namespace fs = std::filesystem;
using namespace pd::ui;
using pd::ui::testing::have_display;
using pd::ui::testing::window_options;

namespace {

// A session folder (a grey photo, the default body and draping model, a fixed code; no fit run).
void write_session(const fs::path& dir) {
  pd::FitSession s;
  s.inputs.image = (dir.parent_path() / "photo.png").string();
  pd::save_image(s.inputs.image, pd::ImageU8{512, 512, 3, std::vector<uint8_t>(512 * 512 * 3, 90)});
  s.image_width = s.image_height = 512;
  s.crop.scale = 1.0;
  s.crop.size = 512;
  s.camera = s.camera_original = pd::Camera::front_view(512, 512);
  s.body = pd::pose_preset("a-pose");
  s.body_path = pd::default_body_path();
  s.code = {0.2f, -0.3f, 0.1f, 0.4f, 0.0f, -0.1f, 0.2f, 0.05f};
  s.points.assign(8192 * 3, 0.0f);
  pd::save_session(dir.string(), s);
}

}  // namespace

TEST(GuiExport, TheExportStepWritesThePlyAsAJob) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("pd_gui_export");
  write_session(tmp.dir / "session");
  const std::string out = (tmp.dir / "outfit.ply").string();
  GuiOptions opt = window_options(12, 1100, 760);
  opt.session_dir = (tmp.dir / "session").string();
  opt.screenshot_path = pd::ui::testing::screenshot_path("export_panel.png");
  opt.configure = [&](AppState& s) {
    s.outfit.allow_other_body = true;
    s.current_step = Step::Export;
    s.exporter.format = 0;
    s.exporter.pose = "walk";
    s.exporter.out = out;
  };
  bool started = false;
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) {
      EXPECT_TRUE(workflow_step(Step::Export).draw);
      s.current_step = Step::Export;  // opening the session showed the Input step
      start_export(s);
      started = true;
      EXPECT_TRUE(export_running(s) || s.exporter.job.state() == pd::Job::State::Done);
      EXPECT_THROW(start_export(s), pd::Error);  // one export at a time
    } else if (i == 2) {
      s.exporter.job.wait();  // the next frame takes the result
    }
  };
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport&) {
    checked = true;
    EXPECT_TRUE(s.modal_message.empty()) << s.modal_message;
    EXPECT_EQ(s.steps[Step::Export], StepState::Done);
    EXPECT_NE(s.exporter.last_summary.find("8192 points (class:"), std::string::npos) << s.exporter.last_summary;
  };
  const GuiResult r = run_gui(opt);
  (void)r;
  ASSERT_TRUE(started && checked);
  const pd::PlyCloud c = pd::read_ply(out);
  EXPECT_EQ(c.size(), 8192u);
  EXPECT_EQ(c.normals.size(), c.points.size());
  EXPECT_EQ(c.rgb.size(), c.points.size());
}

TEST(GuiExport, AFailingExportShowsTheErrorAndKeepsTheOldFile) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("pd_gui_export_bad");
  write_session(tmp.dir / "session");
  const std::string out = (tmp.dir / "outfit.glb").string();
  std::ofstream(out) << "old";
  GuiOptions opt = window_options(6, 900, 600);
  opt.session_dir = (tmp.dir / "session").string();
  opt.configure = [&](AppState& s) {
    s.outfit.allow_other_body = true;
    s.current_step = Step::Export;
    s.exporter.format = 2;
    s.exporter.appearance = (tmp.dir / "missing_look.pt").string();
    s.exporter.out = out;
  };
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) s.current_step = Step::Export, start_export(s);
    if (i == 1) s.exporter.job.wait();
  };
  std::string modal;
  opt.on_exit = [&](AppState& s, Viewport&) { modal = s.modal_title + ": " + s.modal_message; };
  run_gui(opt);
  EXPECT_NE(modal.find("missing_look.pt"), std::string::npos) << modal;
  std::ifstream in(out);
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(s, "old");
}

TEST(GuiExport, AGlbAnimatesThePoseSequenceLoadedInPoseAndShape) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("pd_gui_export_seq");
  write_session(tmp.dir / "session");
  const std::string out = (tmp.dir / "walk.glb").string();
  GuiOptions opt = window_options(8, 1000, 700);
  opt.session_dir = (tmp.dir / "session").string();
  opt.configure = [&](AppState& s) {
    s.outfit.allow_other_body = true;
    s.exporter.format = 2;
    s.exporter.out = out;
  };
  std::string failure;
  opt.on_frame = [&](AppState& s, int i) {
    if (i == 0) {
      s.current_step = Step::Export;
      // Without a loaded sequence the option is refused with a message.
      s.exporter.use_sequence = true;
      if (guarded(s, "export", [&] { start_export(s); })) failure = "exported without a sequence";
      s.modal_message.clear();
      set_sequence(s, pd::pose_sequence_preset({"a-pose", "walk"}, 3, 10.0), "test");
      if (!guarded(s, "export", [&] { start_export(s); })) failure = s.modal_message;
    } else if (i == 2) {
      s.exporter.job.wait();
    }
  };
  run_gui(opt);
  ASSERT_TRUE(failure.empty()) << failure;
  tinygltf::Model m;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&m, &err, &warn, out)) << err;
  ASSERT_EQ(m.animations.size(), 1u);
  const tinygltf::Accessor& times = m.accessors.at(m.animations[0].samplers.at(0).input);
  EXPECT_EQ(times.count, 3u);  // the sequence's 3 frames at its 10 fps
  EXPECT_NEAR(times.maxValues.at(0), 0.2, 1e-6);
}
