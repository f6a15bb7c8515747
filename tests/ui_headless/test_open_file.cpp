// `pointdrape FILE` (a desktop's "Open with", Exec=pointdrape %f), run as the binary on EGL
// headless: a pose sequence opens in the Pose & Shape step, a session.json opens its folder as
// --session does, a missing file is an error.
#include <gtest/gtest.h>

#include <fstream>

#include "core/body/pose_sequence.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

using pd_test::has;
using pd_test::run_shell;

namespace {
std::string gui(const TempDir& d, const std::string& args, int* rc) {
  return run_shell("XDG_STATE_HOME=" + d.dir.string() + " " + PD_TEST_BINARY + " --headless --no-state --frames 2 " + args, rc);
}
}  // namespace

TEST(OpenFile, APoseSequenceOpensInThePoseStep) {
  TempDir d("pd_open_sequence");
  const std::string seq = (d.dir / "loop.json").string();
  pd::save_pose_sequence(seq, pd::pose_sequence_preset({"walk", "squat"}, 30));
  int rc = -1;
  const std::string out = gui(d, "--play " + seq, &rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_FALSE(has(out, "[error]")) << out;
  // A broken one: read as a pose sequence, refused in the error dialog; the app runs on.
  const std::string bad = (d.dir / "bad.json").string();
  { std::ofstream(bad) << "{\"frames\": [{\"pose\": [1, 2]}]}"; }
  const std::string out_bad = gui(d, bad, &rc);
  EXPECT_EQ(rc, 0) << out_bad;
  EXPECT_TRUE(has(out_bad, "Loading the pose sequence " + bad + ": " + bad + ": frames[0].pose")) << out_bad;
}

TEST(OpenFile, ASessionJsonOpensItsFolder) {
  TempDir d("pd_open_session");
  std::filesystem::create_directories(d.dir / "s");
  { std::ofstream(d.dir / "s" / "session.json") << "{\"format\": \"something else\"}"; }
  int rc = -1;
  // Opened as the folder's session (here refused: not a fit session; the app still runs and exits 0).
  const std::string out = gui(d, (d.dir / "s" / "session.json").string(), &rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_TRUE(has(out, "Opening the fit session " + (d.dir / "s").string())) << out;
  const std::string missing = gui(d, (d.dir / "nothing.json").string(), &rc);
  EXPECT_EQ(rc, 1) << missing;
  EXPECT_TRUE(has(missing, "no such file or folder")) << missing;
}
