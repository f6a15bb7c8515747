#include <imgui.h>

#include "ui/panels.h"

namespace pd::ui {

const std::vector<WorkflowStep>& workflow_steps() {
  static const std::vector<WorkflowStep> steps = {
      {Step::Input, "Fit a photo (image, cloth mask, keypoints), or open a fit session folder",
       [](AppState& s) {
         draw_fit_panel(s);
         draw_session_panel(s);
       }},
      {Step::Mask, "Import or draw the clothing segmentation mask (GrabCut from a box, brush strokes)", draw_mask_panel},
      {Step::Keypoints, "Import (OpenPose JSON), drag or place 2D body keypoints", draw_keypoints_panel},
      {Step::Body, "The body model: the bundled default body or your own SMPL-format .npz", draw_body_panel},
      {Step::Outfit, "The outfit code: sliders, random and training outfits; re-draped live on the posed body",
       [](AppState& s) {
         draw_outfit_panel(s);
         draw_semantic_sliders_panel(s);
         draw_wardrobe_panel(s);
       }},
      {Step::Appearance, "Capture the outfit's appearance from the fit session (neural point descriptors, renderer)",
       draw_appearance_panel},
      {Step::PoseShape, "Pose the body (joint rotations, presets) and change its shape (betas)",
       [](AppState& s) {
         draw_pose_panel(s);
         draw_shape_panel(s);
       }},
      {Step::Render, "Render the view to an image file", draw_render_panel},
      {Step::Export, "Export the outfit: points (PLY), a mesh (OBJ) or the skinned body and outfit (glTF .glb)",
       draw_export_panel},
      {Step::Dataset, "Browse a garment dataset folder: outfits, poses, garment meshes and their sampled points",
       draw_dataset_panel},
  };
  return steps;
}

const WorkflowStep& workflow_step(Step step) { return workflow_steps().at(static_cast<size_t>(step)); }

void tooltip(const char* text) {
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled)) {
    ImGui::BeginTooltip();
    ImGui::PushTextWrapPos(ImGui::GetFontSize() * 28.0f);
    ImGui::TextUnformatted(text);
    ImGui::PopTextWrapPos();
    ImGui::EndTooltip();
  }
}

void draw_step_list(AppState& s) {
  const auto& steps = workflow_steps();
  for (int i = 0; i < static_cast<int>(steps.size()); ++i) {
    const WorkflowStep& st = steps[i];
    const bool available = static_cast<bool>(st.draw);
    auto it = s.steps.find(st.step);
    const StepState state = it == s.steps.end() ? StepState::NotStarted : it->second;
    ImGui::PushID(i);
    if (!available) ImGui::BeginDisabled();
    const std::string label = std::to_string(i + 1) + ". " + step_name(st.step);
    if (ImGui::Selectable(label.c_str(), s.current_step == st.step, 0, ImVec2(0, 0))) s.current_step = st.step;
    if (!available) ImGui::EndDisabled();
    if (available)
      tooltip(st.description.c_str());
    else
      tooltip((st.description + "\n(not implemented yet: arrives with a later stage)").c_str());
    ImGui::SameLine(ImGui::GetContentRegionMax().x - ImGui::CalcTextSize("not started").x);
    ImVec4 colour = state == StepState::Done      ? ImVec4(0.45f, 0.85f, 0.45f, 1)
                    : state == StepState::Running ? ImVec4(0.95f, 0.80f, 0.30f, 1)
                    : state == StepState::Stale   ? ImVec4(0.95f, 0.55f, 0.25f, 1)
                                                  : ImVec4(0.55f, 0.55f, 0.55f, 1);
    ImGui::TextColored(colour, "%s", step_state_name(state));
    ImGui::PopID();
  }
}

}  // namespace pd::ui
