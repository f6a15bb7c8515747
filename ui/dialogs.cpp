#include <imgui.h>
#include <imgui_stdlib.h>

#include "ui/panels.h"

namespace pd::ui {

void draw_dialogs(AppState& s) {
  // Error modal: every failed UI action lands here; the session stays as it was.
  if (!s.modal_message.empty() && !ImGui::IsPopupOpen("Error")) ImGui::OpenPopup("Error");
  ImGui::SetNextWindowSize(ImVec2(460, 0), ImGuiCond_Appearing);
  if (ImGui::BeginPopupModal("Error", nullptr, ImGuiWindowFlags_NoSavedSettings)) {
    ImGui::TextColored(ImVec4(0.95f, 0.45f, 0.4f, 1), "%s", s.modal_title.c_str());
    ImGui::Separator();
    ImGui::TextWrapped("%s", s.modal_message.c_str());
    ImGui::Spacing();
    if (ImGui::Button("OK", ImVec2(120, 0)) || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape)) ||
        ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Enter))) {
      s.modal_message.clear();
      s.modal_title.clear();
      ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
  }

  if (s.show_open_body) {
    ImGui::OpenPopup("Open body model");
    s.show_open_body = false;
  }
  ImGui::SetNextWindowSize(ImVec2(520, 0), ImGuiCond_Appearing);
  if (ImGui::BeginPopupModal("Open body model", nullptr, ImGuiWindowFlags_NoSavedSettings)) {
    static std::string path;
    if (path.empty()) path = s.loaded_body_path;
    ImGui::TextWrapped("Path of a body model .npz with SMPL's keys (v_template, shapedirs, J_regressor, weights, "
                       "kintree_table, f; posedirs optional):");
    ImGui::SetNextItemWidth(-1);
    if (ImGui::IsWindowAppearing()) ImGui::SetKeyboardFocusHere();
    const bool enter = ImGui::InputText("##path", &path, ImGuiInputTextFlags_EnterReturnsTrue);
    if (ImGui::Button("Open", ImVec2(120, 0)) || enter) {
      ImGui::CloseCurrentPopup();
      guarded(s, "Opening " + path, [&] { request_body(s, path); });
    }
    ImGui::SameLine();
    if (ImGui::Button("Cancel", ImVec2(120, 0)) || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape)))
      ImGui::CloseCurrentPopup();
    ImGui::EndPopup();
  }

  if (s.show_about) {
    ImGui::OpenPopup("About PointDrape");
    s.show_about = false;
  }
  if (ImGui::BeginPopupModal("About PointDrape", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::TextUnformatted("PointDrape: try outfits on avatars with point-based clothing models");
    ImGui::TextUnformatted("After \"Point-Based Modeling of Human Clothing\" (Zakharkin et al., ICCV 2021).");
    ImGui::Text("OpenGL: %s", s.gl_renderer.c_str());
    ImGui::Text("Dear ImGui %s", ImGui::GetVersion());
    if (ImGui::Button("Close", ImVec2(120, 0))) ImGui::CloseCurrentPopup();
    ImGui::EndPopup();
  }

  if (s.show_help) {
    ImGui::OpenPopup("Controls");
    s.show_help = false;
  }
  if (ImGui::BeginPopupModal("Controls", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    static const char* rows[][2] = {
        {"Left drag", "orbit"},       {"Right / middle drag, Shift+drag", "pan"},
        {"Wheel", "zoom"},            {"F", "frame the body"},
        {"1 / 3 / 7", "front / side / top view"},
        {"B / P / K", "toggle body / points / skeleton"},
        {"L", "toggle the log"},      {"Ctrl+R", "reset the pose"},
        {"Ctrl+Z", "undo (pose, shape, outfit code, mask, keypoints)"}, {"Ctrl+Shift+Z / Ctrl+Y", "redo"},
        {"Ctrl+O", "open a body model"}, {"Ctrl+S", "save settings (autosaved every 2 s and on exit)"},
        {"F12", "save the viewport to viewport.png"}, {"Ctrl+Q", "quit"},
    };
    if (ImGui::BeginTable("keys", 2)) {
      for (auto& r : rows) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(r[0]);
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(r[1]);
      }
      ImGui::EndTable();
    }
    if (ImGui::Button("Close", ImVec2(120, 0))) ImGui::CloseCurrentPopup();
    ImGui::EndPopup();
  }
}

}  // namespace pd::ui
