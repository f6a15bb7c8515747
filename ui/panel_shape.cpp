#include <imgui.h>

#include <random>

#include "ui/panels.h"

namespace pd::ui {

void draw_shape_panel(AppState& s) {
  if (!ImGui::CollapsingHeader("Shape", ImGuiTreeNodeFlags_DefaultOpen)) return;
  for (int i = 0; i < 10; ++i) {
    ImGui::PushID(i);
    const std::string label = "beta " + std::to_string(i);
    ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x - ImGui::CalcTextSize("beta 00").x);
    if (ImGui::SliderFloat(label.c_str(), &s.params.betas[i], -3.0f, 3.0f, "%.2f")) s.pose_dirty = true;
    tooltip(i == 0 ? "Shape coefficient 0: the body model's first principal shape component (largest variation, "
                     "in standard deviations). Ctrl+click to type a value."
                   : "Shape coefficient: a principal component of the body model's shape space, in standard "
                     "deviations (0 = mean shape). Ctrl+click to type a value.");
    ImGui::PopID();
  }
  if (ImGui::Button("Mean shape")) {
    s.params.betas.fill(0.0f);
    s.pose_dirty = true;
  }
  tooltip("All betas to zero");
  ImGui::SameLine();
  static unsigned seed = 1;
  if (ImGui::Button("Random shape")) {
    std::mt19937 rng(seed++);
    std::normal_distribution<float> n(0.0f, 1.0f);
    for (float& b : s.params.betas) b = std::clamp(n(rng), -3.0f, 3.0f);
    s.pose_dirty = true;
  }
  tooltip("Draw betas from the shape prior (standard normal), a new draw per click");
}

}  // namespace pd::ui
