// The Outfit step's "Semantic sliders" and "Wardrobe" sections (logic: ui/wardrobe.cpp).
#include <imgui.h>
#include <imgui_stdlib.h>

#include "ui/panels.h"

namespace pd::ui {

void draw_semantic_sliders_panel(AppState& s) {
  if (!ImGui::CollapsingHeader("Semantic sliders", ImGuiTreeNodeFlags_DefaultOpen)) return;
  const std::vector<const OutfitSlider*> sliders = available_outfit_sliders(s);
  const SemanticSliderState& sem = s.semantic;
  if (!sem.error.empty()) {
    ImGui::TextDisabled("No sliders: %s", sem.error.c_str());
    return;
  }
  ImGui::TextDisabled("Outfit class (nearest training outfits): %s",
                      sem.outfit_class.empty() ? "?" : sem.outfit_class.c_str());
  if (sliders.empty()) {
    ImGui::TextDisabled("This class has no sliders");
    return;
  }
  for (const OutfitSlider* sl : sliders) {
    float a = semantic_slider_amount(s, sl->name);
    ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x * 0.6f);
    if (ImGui::SliderFloat(sl->name.c_str(), &a, -1.0f, 1.0f, "%+.2f"))
      guarded(s, "Moving the '" + sl->name + "' slider", [&] { set_semantic_slider(s, sl->name, a); });
    const std::string tip = "Moves the outfit code along the direction in which the generated garments' " +
                            sl->parameter + " grows (fitted on " + std::to_string(sl->samples) + " training " +
                            sl->outfit_class + " outfits, held-out R^2 " + std::to_string(sl->r2_heldout).substr(0, 4) +
                            "); 1 = half its range. Any other code edit starts the sliders from 0 again";
    tooltip(tip.c_str());
  }
}

void draw_wardrobe_panel(AppState& s) {
  if (!ImGui::CollapsingHeader("Wardrobe", ImGuiTreeNodeFlags_DefaultOpen)) return;
  WardrobeState& w = s.wardrobe;
  if (!w.listed) guarded(s, "Reading the wardrobe", [&] { refresh_wardrobe(s); });
  ImGui::TextDisabled("%s", wardrobe_folder(s).c_str());
  ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x * 0.6f);
  ImGui::InputText("##name", &w.new_name);
  ImGui::SameLine();
  if (ImGui::Button("Keep current outfit"))
    guarded(s, "Keeping the outfit in the wardrobe", [&] { save_outfit_to_wardrobe(s, w.new_name); });
  tooltip("Save the current outfit code (with a thumbnail) to the wardrobe under this name; an outfit of the "
          "same name is replaced");
  if (ImGui::BeginTable("wardrobe", 4, ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingStretchProp)) {
    ImGui::TableSetupColumn("A");
    ImGui::TableSetupColumn("B");
    ImGui::TableSetupColumn("Outfit");
    ImGui::TableSetupColumn("Class");
    ImGui::TableHeadersRow();
    for (int i = 0; i < static_cast<int>(w.items.size()); ++i) {
      ImGui::PushID(i);
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      if (ImGui::RadioButton("##a", w.selected == i)) guarded(s, "Applying a wardrobe outfit", [&] { apply_wardrobe_item(s, i); });
      tooltip("Apply this outfit (A: the first of a blend, the top of a combination)");
      ImGui::TableNextColumn();
      if (ImGui::RadioButton("##b", w.other == i)) w.other = i;
      tooltip("B: the second outfit of a blend, the bottom of a combination");
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(w.items[i].name.c_str());
      if (!w.items[i].appearance.empty()) {
        ImGui::SameLine();
        ImGui::TextDisabled("(look)");
      }
      ImGui::TableNextColumn();
      ImGui::TextDisabled("%s", w.items[i].outfit_class.c_str());
      ImGui::PopID();
    }
    ImGui::EndTable();
  }
  if (w.items.empty()) ImGui::TextDisabled("No outfits kept yet");
  const bool two = w.selected >= 0 && w.other >= 0;
  if (!two) ImGui::BeginDisabled();
  float t = w.blend_t;
  ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x * 0.6f);
  if (ImGui::SliderFloat("Blend A -> B", &t, 0.0f, 1.0f, "%.2f"))
    guarded(s, "Blending wardrobe outfits", [&] { blend_wardrobe_items(s, t); });
  tooltip("The outfit code (1 - t) A + t B, re-draped live");
  if (ImGui::Button("Top of A + bottom of B"))
    guarded(s, "Combining wardrobe outfits", [&] { combine_wardrobe_items(s); });
  tooltip("A's points above the waist with B's below it, on the posed body. The network has one code per outfit, "
          "so a one-piece outfit (dress, jumpsuit) is cut at the waist too: its bodice as the top, its skirt as "
          "the bottom");
  if (!two) ImGui::EndDisabled();
  if (w.selected >= 0) {
    ImGui::SameLine();
    if (ImGui::Button("Remove A")) guarded(s, "Removing a wardrobe outfit", [&] { remove_wardrobe_item_at(s, w.selected); });
  }
  ImGui::SameLine();
  if (ImGui::Button("Refresh")) guarded(s, "Reading the wardrobe", [&] { refresh_wardrobe(s); });
  if (!w.status.empty()) ImGui::TextWrapped("%s", w.status.c_str());
}

}  // namespace pd::ui
