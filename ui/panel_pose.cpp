#include <imgui.h>

#include "render/body_view.h"
#include "ui/panels.h"

namespace pd::ui {
namespace {

struct LimbGroup {
  const char* name;
  std::vector<int> joints;  // SMPL joint indices
};

const std::vector<LimbGroup>& limb_groups() {
  static const std::vector<LimbGroup> groups = {
      {"Global orientation", {0}},
      {"Spine & head", {3, 6, 9, 12, 15}},
      {"Left arm", {13, 16, 18, 20, 22}},
      {"Right arm", {14, 17, 19, 21, 23}},
      {"Left leg", {1, 4, 7, 10}},
      {"Right leg", {2, 5, 8, 11}},
  };
  return groups;
}

}  // namespace

void draw_pose_panel(AppState& s) {
  if (!ImGui::CollapsingHeader("Pose", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ImGui::TextUnformatted("Presets");
  static std::vector<std::string> names;  // read once: pose_preset_names() parses assets/poses/presets.json
  static bool listed = false;
  if (!listed) {
    listed = true;
    guarded(s, "Listing pose presets", [&] { names = pose_preset_names(); });
  }
  float x = 0.0f;
  const float avail = ImGui::GetContentRegionAvail().x;
  for (size_t i = 0; i < names.size(); ++i) {
    const float w = ImGui::CalcTextSize(names[i].c_str()).x + 2 * ImGui::GetStyle().FramePadding.x;
    if (i > 0 && x + w < avail)
      ImGui::SameLine();
    else
      x = 0.0f;
    x += w + ImGui::GetStyle().ItemSpacing.x;
    const bool current = names[i] == s.preset;
    if (current) ImGui::PushStyleColor(ImGuiCol_Button, ImGui::GetStyleColorVec4(ImGuiCol_ButtonActive));
    if (ImGui::Button(names[i].c_str())) guarded(s, "Applying preset " + names[i], [&] { apply_preset(s, names[i]); });
    if (current) ImGui::PopStyleColor();
    tooltip(("Set all joint rotations to the '" + names[i] + "' preset (shape is kept)").c_str());
  }
  if (ImGui::Button("Reset pose")) reset_pose(s);
  tooltip("All joint rotations to zero (T-pose) and translation to zero (shortcut: Ctrl+R)");

  ImGui::Spacing();
  for (const LimbGroup& g : limb_groups()) {
    if (!ImGui::TreeNode(g.name)) continue;
    for (int j : g.joints) {
      ImGui::PushID(j);
      std::array<float, 3> e{s.pose_euler_deg[j * 3], s.pose_euler_deg[j * 3 + 1], s.pose_euler_deg[j * 3 + 2]};
      ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x - ImGui::CalcTextSize("r_shoulder  0").x);
      if (ImGui::SliderFloat3(render::joint_name(j), e.data(), -180.0f, 180.0f, "%.0f\xc2\xb0")) {
        guarded(s, "Rotating a joint", [&] { set_joint_euler(s, j, e); });
        s.preset = "";
      }
      tooltip((std::string("Rotation of ") + render::joint_name(j) +
               " relative to its parent, as X, Y, Z Euler angles in degrees (applied X then Y then Z, body "
               "frame: X to the body's left, Y up, Z forward). Ctrl+click to type a value; the 0 button "
               "resets the joint.")
                  .c_str());
      ImGui::SameLine();
      if (ImGui::SmallButton("0")) set_joint_euler(s, j, {0.0f, 0.0f, 0.0f});
      tooltip("Reset this joint");
      ImGui::PopID();
    }
    if (g.joints.size() == 1 && g.joints[0] == 0) {
      ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x - ImGui::CalcTextSize("r_shoulder  0").x);
      if (ImGui::DragFloat3("translation", s.params.trans.data(), 0.005f, -5.0f, 5.0f, "%.3f m"))
        s.pose_dirty = true;
      tooltip("Body translation in metres (world frame, Y up)");
    }
    ImGui::TreePop();
  }
}

}  // namespace pd::ui
