#include <imgui.h>
#include <imgui_stdlib.h>

#include "ui/panels.h"

namespace pd::ui {

void draw_dataset_panel(AppState& s) {
  DatasetBrowser& d = s.dataset;
  if (!ImGui::CollapsingHeader("Garment dataset", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ImGui::SetNextItemWidth(-1);
  const bool enter = ImGui::InputTextWithHint("##folder", "dataset folder (written by make-garments)", &d.folder_input,
                                              ImGuiInputTextFlags_EnterReturnsTrue);
  tooltip("A folder with dataset.json and one sub-folder per outfit (outfit.json, rest.obj, samples.bin), as "
          "written by `pointdrape make-garments` or `import-cloth3d`");
  if (ImGui::Button("Open dataset folder") || enter) open_dataset(s, d.folder_input);
  if (d.opened) {
    ImGui::SameLine();
    if (ImGui::Button("Close")) close_dataset(s);
  }
  if (!d.error.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.95f, 0.5f, 0.4f, 1));
    ImGui::TextWrapped("%s", d.error.c_str());
    ImGui::PopStyleColor();
  }
  if (!d.opened) return;

  ImGui::TextWrapped("%s: %zu outfits", d.folder.c_str(), d.ids.size());
  if (ImGui::BeginListBox("##outfits", ImVec2(-1, 6.5f * ImGui::GetTextLineHeightWithSpacing()))) {
    for (int i = 0; i < static_cast<int>(d.ids.size()); ++i) {
      const std::string item = d.ids[i] + "  (" + d.classes[i] + ")";
      if (ImGui::Selectable(item.c_str(), i == d.outfit)) show_dataset_sample(s, i, d.pose);
      if (i == d.outfit && ImGui::IsWindowAppearing()) ImGui::SetScrollHereY();
    }
    ImGui::EndListBox();
  }
  const GarmentFrame& f = d.frame;
  int pose = d.pose;
  ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x - ImGui::CalcTextSize("Pose 00").x);
  if (ImGui::SliderInt("Pose", &pose, 0, std::max(0, f.num_samples - 1))) show_dataset_sample(s, d.outfit, pose);
  tooltip("Pose sample of this outfit; the body takes the sample's pose, shape and translation");
  if (!f.vertices.empty()) {
    const std::string seq = d.pose < static_cast<int>(d.data.samples.size()) ? d.data.samples[d.pose].sequence : "";
    ImGui::Text("%s, %zu vertices, %zu faces, %zu points", f.garment_class.c_str(), f.vertices.size() / 3,
                f.faces.size() / 3, f.points.size() / 3);
    if (!seq.empty()) ImGui::TextDisabled("pose sequence: %s", seq.c_str());
    if (d.data.body_path != "default" && !d.data.body_path.empty())
      ImGui::TextDisabled("simulated on body %s", d.data.body_path.c_str());
  }
  ImGui::Checkbox("Garment mesh", &d.show_garment);
  tooltip("The simulated garment mesh of this sample (blue, shaded)");
  ImGui::SameLine();
  ImGui::Checkbox("Sampled points", &d.show_points);
  tooltip("The sample's 8192 points, uniform on the draped surface (the draping network's training target)");
  if (ImGui::TreeNode("Template parameters")) {
    ImGui::TextWrapped("%s", f.params_json.c_str());
    ImGui::TreePop();
  }
}

}  // namespace pd::ui
