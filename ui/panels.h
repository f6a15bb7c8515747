// The panels of the window. One file per panel (ui/panel_*.cpp); each draws
// ImGui widgets from and into AppState. To add a workflow step's controls,
// write ui/panel_<step>.cpp and set its `draw` in workflow_steps() (ui/steps.cpp).
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "ui/app_state.h"

namespace pd::ui {

struct WorkflowStep {
  Step step;                // its name is step_name(step) ("Input", "Mask", ... as in DESIGN.md)
  std::string description;  // tooltip
  std::function<void(AppState&)> draw;  // right-panel controls; empty: not implemented yet (disabled)
};

// The numbered workflow (left panel), in order: workflow_steps()[i].step == Step(i).
const std::vector<WorkflowStep>& workflow_steps();
const WorkflowStep& workflow_step(Step step);

void draw_step_list(AppState& s);    // steps.cpp: left panel content
void draw_body_panel(AppState& s);   // panel_body.cpp: body model file and its facts
void draw_pose_panel(AppState& s);   // panel_pose.cpp: presets, per-joint rotations
void draw_shape_panel(AppState& s);  // panel_shape.cpp: betas
void draw_view_panel(AppState& s);   // panel_view.cpp: layers, colouring, camera, frame time
void draw_render_panel(AppState& s); // panel_render.cpp: save the view / render a PNG
void draw_outfit_panel(AppState& s); // panel_outfit.cpp: outfit code sliders, random/training outfits, drape rate
void draw_semantic_sliders_panel(AppState& s);  // panel_wardrobe.cpp: longer / wider / looser / longer sleeves
void draw_wardrobe_panel(AppState& s);          // panel_wardrobe.cpp: keep, apply, blend, combine outfits
void draw_dataset_panel(AppState& s); // panel_dataset.cpp: garment dataset browser
void draw_session_panel(AppState& s); // panel_session.cpp: fit session (photo, mask, keypoints)
void draw_fit_panel(AppState& s);     // panel_fit.cpp: fit a photo (body, then outfit) as a job
void draw_export_panel(AppState& s);  // panel_export.cpp: the session's outfit to PLY / OBJ / glb as a job
void draw_appearance_panel(AppState& s);  // panel_appearance.cpp: capture the session's look as a job
void release_panel_textures();            // panel_appearance.cpp: its GL textures, before the context goes
void draw_photo_inputs(AppState& s);  // panel_photo.cpp: photo (file/folder/video frame), mask and keypoints files
void draw_mask_panel(AppState& s);      // panel_photo.cpp: mask import, overlay, GrabCut box + strokes, undo, save
void draw_keypoints_panel(AppState& s); // panel_photo.cpp: OpenPose import, person, drag/missing/re-place, undo, save
void draw_menu_bar(AppState& s);     // menu_bar.cpp
void draw_status_bar(AppState& s, float x, float y, float w, float h);  // status_bar.cpp: status + log
float shown_frame_ms(AppState& s);  // status_bar.cpp: s.frame_ms as shown, refreshed twice a second
void draw_dialogs(AppState& s);      // dialogs.cpp: error modal, about, help, open body
void handle_shortcuts(AppState& s);  // menu_bar.cpp

// Small helpers shared by panels.
void tooltip(const char* text);  // tooltip on the last item when hovered
// A path field applied on Enter or with the button next to it (panel_photo.cpp); true when applied.
bool path_row(const char* id, const char* hint, std::string& value, const char* button, const char* tip);

}  // namespace pd::ui
