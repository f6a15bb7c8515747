#include <GLFW/glfw3.h>
#include <imgui.h>

#include "ui/panels.h"

namespace pd::ui {

void draw_menu_bar(AppState& s) {
  if (!ImGui::BeginMainMenuBar()) return;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("Open body model...", "Ctrl+O")) s.show_open_body = true;
    if (ImGui::MenuItem("Default body")) guarded(s, "Loading the default body", [&] { request_body(s, ""); });
    // No native file dialog: these open the step whose panel has the folder field.
    if (ImGui::MenuItem("Fit a photo / open a fit session...")) s.current_step = Step::Input;
    if (ImGui::MenuItem("Browse a garment dataset...")) s.current_step = Step::Dataset;
    ImGui::Separator();
    if (ImGui::MenuItem("Save settings", "Ctrl+S", false, !s.state_file.empty()))
      guarded(s, "Saving settings", [&] {
        save_state(s);
        log_info("settings saved to ", s.state_file);
      });
    if (ImGui::MenuItem("Save viewport image", "F12")) s.save_view_path = "viewport.png";
    ImGui::Separator();
    if (ImGui::MenuItem("Quit", "Ctrl+Q")) s.quit = true;
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Edit")) {
    if (ImGui::MenuItem("Undo", "Ctrl+Z", false, can_undo(s))) undo_edit(s);
    if (ImGui::MenuItem("Redo", "Ctrl+Shift+Z", false, can_redo(s))) redo_edit(s);
    ImGui::TextDisabled("%zu undo / %zu redo steps", s.history.undo.size(), s.history.redo.size());
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    ImGui::MenuItem("Body", "B", &s.view.show_body);
    ImGui::MenuItem("Drape points", "P", &s.view.show_points);
    ImGui::MenuItem("Skeleton", "K", &s.view.show_skeleton);
    ImGui::MenuItem("Outfit", nullptr, &s.view.show_outfit);
    ImGui::MenuItem("Image view (session camera)", nullptr, &s.view.image_view, !s.overlays.image_rgba.empty());
    ImGui::MenuItem("Colour body by part", nullptr, &s.view.color_body_by_part);
    ImGui::Separator();
    if (ImGui::MenuItem("Frame body", "F")) s.frame_camera = true;
    if (ImGui::MenuItem("Front view", "1")) s.camera.yaw_deg = 0, s.camera.pitch_deg = 0;
    if (ImGui::MenuItem("Left side view", "3")) s.camera.yaw_deg = 90, s.camera.pitch_deg = 0;
    ImGui::Separator();
    ImGui::MenuItem("Log", "L", &s.log_open);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Help")) {
    if (ImGui::MenuItem("Controls", "F1")) s.show_help = true;
    if (ImGui::MenuItem("About PointDrape")) s.show_about = true;
    ImGui::EndMenu();
  }
  ImGui::EndMainMenuBar();
}

void handle_shortcuts(AppState& s) {
  ImGuiIO& io = ImGui::GetIO();
  if (io.WantTextInput) return;
  // ImGui 1.86's GLFW backend indexes io.KeysDown by GLFW key codes.
  auto pressed = [](int glfw_key) { return ImGui::IsKeyPressed(glfw_key, false); };
  if (io.KeyCtrl) {
    if (pressed(GLFW_KEY_Q)) s.quit = true;
    if (pressed(GLFW_KEY_O)) s.show_open_body = true;
    if (pressed(GLFW_KEY_R)) reset_pose(s);
    // Pose, shape, outfit code, mask and keypoint edits (ui/history.h).
    if (pressed(GLFW_KEY_Z)) guarded(s, io.KeyShift ? "Redo" : "Undo", [&] { io.KeyShift ? redo_edit(s) : undo_edit(s); });
    if (pressed(GLFW_KEY_Y)) guarded(s, "Redo", [&] { redo_edit(s); });
    if (pressed(GLFW_KEY_S) && !s.state_file.empty())
      guarded(s, "Saving settings", [&] {
        save_state(s);
        log_info("settings saved to ", s.state_file);
      });
    return;
  }
  if (pressed(GLFW_KEY_B)) s.view.show_body = !s.view.show_body;
  if (pressed(GLFW_KEY_P)) s.view.show_points = !s.view.show_points;
  if (pressed(GLFW_KEY_K)) s.view.show_skeleton = !s.view.show_skeleton;
  if (pressed(GLFW_KEY_L)) s.log_open = !s.log_open;
  if (pressed(GLFW_KEY_F)) s.frame_camera = true;
  if (pressed(GLFW_KEY_1)) s.camera.yaw_deg = 0, s.camera.pitch_deg = 0;
  if (pressed(GLFW_KEY_3)) s.camera.yaw_deg = 90, s.camera.pitch_deg = 0;
  if (pressed(GLFW_KEY_7)) s.camera.yaw_deg = 0, s.camera.pitch_deg = 89;
  if (pressed(GLFW_KEY_F1)) s.show_help = true;
  if (pressed(GLFW_KEY_F12)) s.save_view_path = "viewport.png";
}

}  // namespace pd::ui
