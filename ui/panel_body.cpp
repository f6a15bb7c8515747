#include <imgui.h>

#include "ui/panels.h"

namespace pd::ui {

void draw_body_panel(AppState& s) {
  if (!ImGui::CollapsingHeader("Body model", ImGuiTreeNodeFlags_DefaultOpen)) return;
  if (s.body_job.running()) {
    ImGui::TextUnformatted("Loading...");
  } else if (!s.body) {
    ImGui::TextColored(ImVec4(0.95f, 0.5f, 0.4f, 1), "No body model loaded");
  }
  if (s.body) {
    ImGui::TextWrapped("File: %s", s.loaded_body_path.c_str());
    ImGui::Text("%d vertices, %zu faces, %d betas", s.body->num_vertices(), s.body->faces().size() / 3,
                s.body->num_betas());
    ImGui::Text("%zu drape points", s.drape_points.size() / 3);
  }
  if (ImGui::Button("Open body file...")) s.show_open_body = true;
  tooltip("Load another body model: a .npz with SMPL's keys (v_template, shapedirs, J_regressor, weights, "
          "kintree_table, f), e.g. your own converted SMPL file");
  ImGui::SameLine();
  if (ImGui::Button("Default body"))
    guarded(s, "Loading the default body", [&] { request_body(s, ""); });
  tooltip("The bundled generated mannequin (assets/body/default.npz)");
}

}  // namespace pd::ui
