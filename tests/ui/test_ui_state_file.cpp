// UI-state persistence (ui/ui_state_file.h): ui_state.json round trip, malformed values, old files.
#include <gtest/gtest.h>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>

#include <unistd.h>

#include "core/util/files.h"
#include "ui/app_state.h"

namespace fs = std::filesystem;
using namespace pd::ui;

TEST(UiState, JsonRoundTripKeepsEveryPersistedValue) {
  AppState a;
  a.window_width = 1111;
  a.window_height = 777;
  a.body_path = "/some/where/body.npz";
  a.params.betas[3] = 1.25f;
  a.params.pose[16 * 3 + 2] = -0.5f;
  a.params.trans[1] = 0.2f;
  a.preset = "walk";
  a.current_step = Step::Body;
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
  a.overlays.mask_alpha = 0.7f;
  a.overlays.show_keypoints = false;
  AppState b;
  state_from_json(b, state_to_json(a));
  EXPECT_EQ(b.window_width, 1111);
  EXPECT_EQ(b.window_height, 777);
  EXPECT_EQ(b.body_path, a.body_path);
  EXPECT_EQ(b.params.betas, a.params.betas);
  EXPECT_EQ(b.params.pose, a.params.pose);
  EXPECT_EQ(b.params.trans, a.params.trans);
  EXPECT_EQ(b.preset, "walk");
  EXPECT_EQ(b.current_step, Step::Body);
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
  EXPECT_FLOAT_EQ(b.overlays.mask_alpha, 0.7f);
  EXPECT_FALSE(b.overlays.show_keypoints);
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

TEST(UiState, CurrentStepIsSavedByNameAndOldIndexFilesStillLoad) {
  AppState a;
  a.current_step = Step::Dataset;
  const nlohmann::json j = nlohmann::json::parse(state_to_json(a));
  EXPECT_EQ(j.at("current_step").get<std::string>(), "Dataset");
  AppState b;
  state_from_json(b, R"({"current_step": "Pose & Shape"})");
  EXPECT_EQ(b.current_step, Step::PoseShape);
  // Files written before steps were saved by name hold the step's index in the list.
  state_from_json(b, R"({"current_step": 4})");
  EXPECT_EQ(b.current_step, Step::Outfit);
  state_from_json(b, R"({"current_step": 9})");
  EXPECT_EQ(b.current_step, Step::Dataset);
  // Unknown names and indices outside the list keep the value loaded before.
  state_from_json(b, R"({"current_step": "Nope"})");
  EXPECT_EQ(b.current_step, Step::Dataset);
  state_from_json(b, R"({"current_step": 42})");
  EXPECT_EQ(b.current_step, Step::Dataset);
}
