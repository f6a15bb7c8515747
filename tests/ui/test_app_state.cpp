// UI state without a window: pose slider math, persistence, error capture.
#include <gtest/gtest.h>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <filesystem>
#include <random>

#include "core/util/error.h"
#include "core/util/files.h"
#include "ui/app_state.h"

namespace fs = std::filesystem;
using namespace pd::ui;

namespace {
glm::mat3 aa_matrix(const std::array<float, 3>& aa) {
  glm::vec3 v(aa[0], aa[1], aa[2]);
  float a = glm::length(v);
  return a < 1e-8f ? glm::mat3(1.0f) : glm::mat3_cast(glm::angleAxis(a, v / a));
}
}  // namespace

TEST(PoseSliders, EulerAndAxisAngleDescribeTheSameRotation) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ab(-170.0f, 170.0f), mid(-80.0f, 80.0f);
  for (int i = 0; i < 200; ++i) {
    const std::array<float, 3> e{ab(rng), mid(rng), ab(rng)};
    const auto aa = euler_deg_to_axis_angle(e);
    // R = Rx(a) Ry(b) Rz(c) built independently with glm quaternions.
    const glm::quat q = glm::angleAxis(glm::radians(e[0]), glm::vec3(1, 0, 0)) *
                        glm::angleAxis(glm::radians(e[1]), glm::vec3(0, 1, 0)) *
                        glm::angleAxis(glm::radians(e[2]), glm::vec3(0, 0, 1));
    const glm::mat3 expected = glm::mat3_cast(q), got = aa_matrix(aa);
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) ASSERT_NEAR(got[c][r], expected[c][r], 1e-4f) << i;
    const auto back = axis_angle_to_euler_deg(aa);
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(back[k], e[k], 0.05f) << i << " axis " << k;
  }
  // A pure rotation about X by 30 degrees.
  const auto aa = euler_deg_to_axis_angle({30, 0, 0});
  EXPECT_NEAR(aa[0], glm::radians(30.0f), 1e-5f);
  EXPECT_NEAR(aa[1], 0.0f, 1e-6f);
}

TEST(PoseSliders, SetJointEulerUpdatesOnlyThatJoint) {
  AppState s;
  s.pose_dirty = false;
  set_joint_euler(s, 18, {0, -45, 0});
  EXPECT_TRUE(s.pose_dirty);
  EXPECT_NEAR(s.params.pose[18 * 3 + 1], glm::radians(-45.0f), 1e-5f);
  for (int i = 0; i < 72; ++i)
    if (i / 3 != 18) EXPECT_EQ(s.params.pose[i], 0.0f);
  EXPECT_THROW(set_joint_euler(s, 24, {0, 0, 0}), pd::Error);
}

TEST(UiState, JsonRoundTripKeepsEveryPersistedValue) {
  AppState a;
  a.window_width = 1111;
  a.window_height = 777;
  a.body_path = "/some/where/body.npz";
  a.params.betas[3] = 1.25f;
  a.params.pose[16 * 3 + 2] = -0.5f;
  a.params.trans[1] = 0.2f;
  a.preset = "walk";
  a.current_step = 3;
  a.log_open = true;
  a.view.show_points = true;
  a.view.point_size_px = 6.5f;
  a.view.point_coloring = pd::render::PointColoring::Uniform;
  a.camera.yaw_deg = 33.0f;
  a.camera.target = {0.1f, 0.2f, 0.3f};
  a.outfit.code = {0.5f, -0.25f, 0, 0, 0, 0, 0, 0.125f};
  a.outfit.model_path = "/models/m.pt";
  a.outfit.random_seed = 17;
  a.view.show_outfit = false;
  a.view.image_view = false;
  a.dataset.folder = "/data/garments";
  a.dataset.outfit = 4;
  a.dataset.pose = 2;
  a.dataset.show_points = false;
  a.session.mask_alpha = 0.7f;
  a.session.show_keypoints = false;
  AppState b;
  state_from_json(b, state_to_json(a));
  EXPECT_EQ(b.window_width, 1111);
  EXPECT_EQ(b.window_height, 777);
  EXPECT_EQ(b.body_path, a.body_path);
  EXPECT_EQ(b.params.betas, a.params.betas);
  EXPECT_EQ(b.params.pose, a.params.pose);
  EXPECT_EQ(b.params.trans, a.params.trans);
  EXPECT_EQ(b.preset, "walk");
  EXPECT_EQ(b.current_step, 3);
  EXPECT_TRUE(b.log_open);
  EXPECT_TRUE(b.view.show_points);
  EXPECT_FLOAT_EQ(b.view.point_size_px, 6.5f);
  EXPECT_EQ(b.view.point_coloring, pd::render::PointColoring::Uniform);
  EXPECT_FLOAT_EQ(b.camera.yaw_deg, 33.0f);
  EXPECT_FLOAT_EQ(b.camera.target.z, 0.3f);
  EXPECT_FALSE(b.frame_camera);  // a saved camera is kept, not re-framed
  EXPECT_EQ(b.outfit.code, a.outfit.code);
  EXPECT_EQ(b.outfit.model_path, "/models/m.pt");
  EXPECT_EQ(b.outfit.random_seed, 17u);
  EXPECT_FALSE(b.view.show_outfit);
  EXPECT_FALSE(b.view.image_view);
  EXPECT_EQ(b.dataset.folder, "/data/garments");
  EXPECT_EQ(b.dataset.folder_input, "/data/garments");  // the text field shows the last folder
  EXPECT_EQ(b.dataset.outfit, 4);
  EXPECT_EQ(b.dataset.pose, 2);
  EXPECT_FALSE(b.dataset.show_points);
  EXPECT_FLOAT_EQ(b.session.mask_alpha, 0.7f);
  EXPECT_FALSE(b.session.show_keypoints);
  // The sliders follow the loaded pose.
  EXPECT_NEAR(b.pose_euler_deg[16 * 3 + 2], glm::degrees(-0.5f), 1e-3f);
}

TEST(UiState, MalformedValuesKeepDefaultsAndBadFilesDoNotThrow) {
  AppState s;
  state_from_json(s, R"({"window": {"width": "wide"}, "betas": [1, 2], "view": {"point_size_px": 1000},
                         "preset": 5, "unknown_key": true})");
  EXPECT_EQ(s.window_width, AppState().window_width);
  EXPECT_EQ(s.params.betas[0], 0.0f);  // wrong length: ignored
  EXPECT_LE(s.view.point_size_px, 32.0f);
  EXPECT_EQ(s.preset, "t-pose");
  EXPECT_THROW(state_from_json(s, "{not json"), std::exception);

  const fs::path dir = fs::temp_directory_path() / ("pd_ui_state_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  s.state_file = (dir / "ui_state.json").string();
  pd::write_file_atomic(s.state_file, "garbage {");
  EXPECT_NO_THROW(load_state(s));
  s.params.betas[0] = 2.0f;
  save_state(s);
  AppState t;
  t.state_file = s.state_file;
  load_state(t);
  EXPECT_EQ(t.params.betas[0], 2.0f);
  fs::remove_all(dir);
}

TEST(UiState, GuardedActionShowsTheErrorInsteadOfThrowing) {
  AppState s;
  const bool ok = guarded(s, "Opening foo.npz", [] { pd::throw_error("foo.npz", "missing key 'weights'"); });
  EXPECT_FALSE(ok);
  EXPECT_EQ(s.modal_title, "Opening foo.npz failed");
  EXPECT_NE(s.modal_message.find("missing key 'weights'"), std::string::npos);
  EXPECT_TRUE(guarded(s, "nothing", [] {}));
}

TEST(UiState, UnknownPresetIsAnErrorAndKeepsThePose) {
  AppState s;
  s.params.pose[5] = 0.3f;
  EXPECT_FALSE(guarded(s, "preset", [&] { apply_preset(s, "no-such-preset"); }));
  EXPECT_EQ(s.params.pose[5], 0.3f);
  apply_preset(s, "t-pose");
  EXPECT_EQ(s.params.pose[5], 0.0f);
}

TEST(UiState, LogBufferKeepsTheNewestLines) {
  LogBuffer log;
  for (int i = 0; i < 1500; ++i) log.add(pd::LogLevel::Info, std::to_string(i));
  EXPECT_EQ(log.count(), 1500u);
  EXPECT_EQ(log.lines().size(), 1000u);
  EXPECT_EQ(log.last().text, "1499");
}
