#include <imgui.h>
#include <imgui_stdlib.h>

#include "ui/panels.h"

namespace pd::ui {

void draw_outfit_panel(AppState& s) {
  OutfitState& o = s.outfit;
  if (!ImGui::CollapsingHeader("Outfit code", ImGuiTreeNodeFlags_DefaultOpen)) return;
  const DrapeModelInfo& m = o.model;
  using Status = DrapeModelInfo::Status;
  if (m.status == Status::Loading || (m.status == Status::None && !s.body)) {
    ImGui::TextUnformatted("Loading the draping model...");
  } else if (m.status == Status::Failed) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.95f, 0.5f, 0.4f, 1));
    ImGui::TextWrapped("Draping model not available: %s", m.error.c_str());
    ImGui::PopStyleColor();
    if (!o.allow_other_body && m.error.find("another body") != std::string::npos) {
      if (ImGui::Button("Use it anyway")) o.allow_other_body = true;  // update_outfit reloads without the check
      tooltip("Load the model without checking that it was trained for this body model. The network still "
              "runs on this body's points, but its outfits fit the body it was trained for");
    }
  }
  if (!o.error.empty() && o.error != m.error) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.95f, 0.5f, 0.4f, 1));
    ImGui::TextWrapped("%s", o.error.c_str());
    ImGui::PopStyleColor();
  }
  const bool ready = m.status == Status::Ready;
  if (!ready) ImGui::BeginDisabled();

  // Code sliders. The network projects the code into the unit ball (z / max(1, |z|)).
  std::vector<float> code = o.code;
  code.resize(m.code_dim, 0.0f);
  bool changed = false;
  for (int i = 0; i < m.code_dim; ++i) {
    ImGui::PushID(i);
    const std::string label = "z" + std::to_string(i);
    ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x - ImGui::CalcTextSize("z00").x);
    changed |= ImGui::SliderFloat(label.c_str(), &code[i], -1.0f, 1.0f, "%.3f");
    tooltip("One number of the 8-number outfit code. The draping network projects the whole code into the "
            "unit ball (z / max(1, |z|)) before use. Ctrl+click to type a value.");
    ImGui::PopID();
  }
  if (changed) guarded(s, "Editing the outfit code", [&] { set_outfit_code(s, code); });
  const float norm = code_norm(o.code);
  if (norm > 1.0f)
    ImGui::TextDisabled("|z| = %.2f > 1: the network uses z / %.2f", norm, norm);
  else
    ImGui::TextDisabled("|z| = %.2f (inside the unit ball: used as is)", norm);

  if (ImGui::Button("Random outfit")) guarded(s, "Random outfit", [&] { random_outfit(s); });
  tooltip("A random training outfit's code (a random code in the ball when the model has none); a new seed per click");
  ImGui::SameLine();
  if (ImGui::Button("Reset")) guarded(s, "Resetting the outfit code", [&] { reset_outfit(s); });
  tooltip("All code numbers to 0 (the centre of the code space)");
  ImGui::SameLine();
  ImGui::TextDisabled("next seed %lu", o.random_seed);

  const int n = static_cast<int>(m.training_codes.size());
  if (n > 0) {
    std::string preview = o.training_index >= 0 && o.training_index < n
                              ? "#" + std::to_string(o.training_index) + " " + m.training_classes[o.training_index]
                              : std::string("(edited)");
    if (ImGui::BeginCombo("Training outfit", preview.c_str())) {
      for (int i = 0; i < n; ++i) {
        const std::string item = "#" + std::to_string(i) + " " + m.training_classes[i];
        if (ImGui::Selectable(item.c_str(), i == o.training_index))
          guarded(s, "Selecting a training outfit", [&] { select_training_outfit(s, i); });
      }
      ImGui::EndCombo();
    }
    tooltip("The GLO codes the network was trained with, one per training outfit (garment class shown)");
  } else if (ready) {
    ImGui::TextDisabled("The model lists no training outfits");
  }
  if (!ready) ImGui::EndDisabled();

  ImGui::Checkbox("Show / drape the outfit", &s.view.show_outfit);
  tooltip("Drape the outfit on the posed body and show its points (orange). Re-drapes live whenever the code, "
          "the pose or the shape changes");
  ImGui::Text("Last drape %.1f ms, %.1f drapes/s", o.last_drape_ms, o.drapes_per_s);
  tooltip("Wall time of the last network evaluation, and drapes finished during the last second");
  if (o.sustained_drapes_per_s > 0)
    ImGui::TextDisabled("Sustained while a slider moves: %.1f drapes/s", o.sustained_drapes_per_s);
  ImGui::TextDisabled("%zu outfit points, %lu drapes, %lu superseded", o.points.size() / 3,
                      s.drape_worker.completed(), s.drape_worker.superseded());
  tooltip("Requests are coalesced: a request that arrives while the network runs replaces the waiting one");

  if (ImGui::TreeNode("Draping model")) {
    static std::string path;
    static bool init = false;
    if (!init) path = o.model_path, init = true;
    ImGui::SetNextItemWidth(-1);
    ImGui::InputTextWithHint("##model", "(shipped model: assets/models/drape_default.pt)", &path);
    if (ImGui::Button("Load model")) guarded(s, "Loading the draping model", [&] { request_outfit_model(s, path); });
    tooltip("A model file written by `pointdrape train-drape`, trained for the loaded body; empty = the shipped one");
    ImGui::TextDisabled("%s", m.model_path.empty() ? "shipped model" : m.model_path.c_str());
    ImGui::TreePop();
  }
}

}  // namespace pd::ui
