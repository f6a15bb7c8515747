#include <imgui.h>
#include <imgui_stdlib.h>

#include "ui/panels.h"

namespace pd::ui {

void draw_render_panel(AppState& s) {
  if (!ImGui::CollapsingHeader("Render", ImGuiTreeNodeFlags_DefaultOpen)) return;
  static std::string path = "render.png";
  static int size[2] = {1024, 1024};
  ImGui::InputText("File", &path);
  tooltip("PNG file to write (relative paths are relative to the working directory)");
  ImGui::InputInt2("Size", size);
  tooltip("Image width and height in pixels (the current view, re-framed to this aspect)");
  size[0] = std::clamp(size[0], 16, 8192);
  size[1] = std::clamp(size[1], 16, 8192);
  if (ImGui::Button("Render PNG")) s.render_request = {path, size[0], size[1]};
  tooltip("Render the current view offscreen (anti-aliased) at the size above");
  ImGui::SameLine();
  if (ImGui::Button("Save viewport")) s.save_view_path = path;
  tooltip("Write the viewport exactly as shown");
}

}  // namespace pd::ui
