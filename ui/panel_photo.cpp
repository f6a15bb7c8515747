// The photo inputs' panels: the Input step's photo/mask/keypoints fields, the Mask step and the
// Keypoints step (logic in ui/photo.cpp; the viewport turns mouse drags on the image into
// mask_tool_* / keypoint_* calls).
#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cstdio>

#include "core/util/files.h"
#include "ui/panels.h"

namespace pd::ui {
namespace {

void error_text(const std::string& e) {
  if (e.empty()) return;
  ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.95f, 0.5f, 0.4f, 1));
  ImGui::TextWrapped("%s", e.c_str());
  ImGui::PopStyleColor();
}

void overlay_controls(AppState& s, bool mask) {
  PhotoOverlays& v = s.overlays;
  ImGui::Checkbox("Image view", &s.view.image_view);
  tooltip("Look through the working camera at the photo (off: the orbit camera)");
  ImGui::SameLine();
  if (mask) {
    ImGui::Checkbox("Overlay", &v.show_mask);
    tooltip("The cloth mask over the photo (green)");
    ImGui::SameLine();
    ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x - ImGui::CalcTextSize("alpha").x);
    ImGui::SliderFloat("alpha", &v.mask_alpha, 0.0f, 1.0f, "%.2f");
  } else {
    ImGui::Checkbox("Show keypoints", &v.show_keypoints);
  }
}

// LIP / CIHP human-parsing class names (ids 0..19).
const char* const kParsingNames[20] = {"background", "hat",       "hair",      "glove",     "sunglasses",
                                       "upper-clothes", "dress",  "coat",      "socks",     "pants",
                                       "jumpsuits", "scarf",      "skirt",     "face",      "left-arm",
                                       "right-arm", "left-leg",   "right-leg", "left-shoe", "right-shoe"};

}  // namespace

bool path_row(const char* id, const char* hint, std::string& value, const char* button, const char* tip) {
  ImGui::PushID(id);
  ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x - ImGui::CalcTextSize(button).x -
                          ImGui::GetStyle().FramePadding.x * 2 - ImGui::GetStyle().ItemSpacing.x);
  const bool enter = ImGui::InputTextWithHint("##path", hint, &value, ImGuiInputTextFlags_EnterReturnsTrue);
  tooltip(tip);
  ImGui::SameLine();
  const bool pressed = ImGui::Button(button);
  ImGui::PopID();
  return enter || pressed;
}

void draw_photo_inputs(AppState& s) {
  PhotoInputs& p = s.photo;
  FitRun& f = s.fit;
  if (path_row("image", "photo, image folder or video (default: the sample)", f.image, "Load",
               "PNG/JPEG of a dressed person, a folder of images, or a video (mp4, avi, mov, mkv, webm); shown at "
               "once through the working camera"))
    load_photo(s, f.image.empty() ? asset_path("samples/sample.png") : f.image);
  error_text(p.error);
  if (p.frame_count > 1) {
    ImGui::SetNextItemWidth(-1);
    int frame = p.frame;
    if (ImGui::SliderInt("##frame", &frame, 0, p.frame_count - 1, p.is_video ? "frame %d" : "image %d") &&
        frame != p.frame)
      set_photo_frame(s, frame);
    tooltip(p.is_video ? "Video frame to fit" : "Image of the folder to fit");
  }
  if (!p.rgb.empty()) ImGui::TextDisabled("%dx%d  %s", p.width, p.height, p.image_file.c_str());
  if (path_row("mask", "cloth mask (default: the sample's)", f.mask, "Import",
               "Cloth segmentation: binary PNG, a CIHP/LIP label map, or the paper's RGBA format (Mask step: format, "
               "classes, GrabCut, strokes)"))
    import_mask(s, f.mask);
  error_text(s.mask_edit.mask_error);
  if (path_row("keypoints", "OpenPose keypoints JSON (default: the sample's)", f.keypoints, "Import",
               "OpenPose BODY_25 or COCO-18 JSON of the same image (Keypoints step: person, drag, place)"))
    import_keypoints(s, f.keypoints);
  error_text(s.keypoints_edit.keypoints_error);
}

void draw_mask_panel(AppState& s) {
  const PhotoInputs& ph = s.photo;
  MaskEdit& p = s.mask_edit;
  if (ph.rgb.empty()) {
    ImGui::TextWrapped("Load a photo in the Input step first.");
    error_text(ph.error);
    return;
  }
  if (ImGui::CollapsingHeader("Import", ImGuiTreeNodeFlags_DefaultOpen)) {
    const char* formats[] = {"auto", "binary", "label map (CIHP/LIP)", "RGBA alpha - red"};
    ImGui::SetNextItemWidth(-1);
    ImGui::Combo("##format", &p.mask_format, formats, 4);
    tooltip("auto: RGBA -> alpha minus red; ids 0..19 -> label map; else binary (any channel > 127)");
    if (p.mask_format == 2 || p.mask_format == 0) {
      if (ImGui::TreeNode("Clothing classes")) {
        for (int id = 1; id < 20; ++id) {
          bool on = std::find(p.mask_classes.begin(), p.mask_classes.end(), id) != p.mask_classes.end();
          char label[48];
          std::snprintf(label, sizeof(label), "%d %s", id, kParsingNames[id]);
          if (ImGui::Checkbox(label, &on)) {
            p.mask_classes.erase(std::remove(p.mask_classes.begin(), p.mask_classes.end(), id), p.mask_classes.end());
            if (on) p.mask_classes.push_back(id);
            std::sort(p.mask_classes.begin(), p.mask_classes.end());
          }
          if (id % 2 == 1 && id != 19) ImGui::SameLine(ImGui::GetContentRegionAvail().x * 0.5f);
        }
        if (ImGui::SmallButton("Default {5,6,7,9,10,12}")) p.mask_classes = kClothingLabelIds;
        ImGui::TreePop();
      }
    }
    if (path_row("maskfile", "mask file (PNG)", s.fit.mask, "Import", "Replaces the mask (the old one can be undone)"))
      import_mask(s, s.fit.mask);
  }
  error_text(p.mask_error);
  overlay_controls(s, true);
  if (p.mask.empty())
    ImGui::TextDisabled("No mask: import one, or drag a box on the image");
  else
    ImGui::Text("%zu cloth pixels (%.1f%%)%s", p.mask.count(), 100.0 * p.mask.count() / p.mask.data.size(),
                p.mask_edited ? ", edited" : "");
  if (ImGui::CollapsingHeader("Mask tool", ImGuiTreeNodeFlags_DefaultOpen)) {
    int tool = static_cast<int>(p.tool);
    ImGui::RadioButton("Box", &tool, 0);
    tooltip("Drag a box around the clothing on the image: GrabCut segments it (background job)");
    ImGui::SameLine();
    ImGui::RadioButton("Foreground", &tool, 1);
    tooltip("Paint cloth on the image (green circle); Re-run GrabCut refines with the strokes");
    ImGui::SameLine();
    ImGui::RadioButton("Background", &tool, 2);
    tooltip("Paint not-cloth on the image (red circle)");
    p.tool = static_cast<MaskTool>(tool);
    ImGui::SetNextItemWidth(-1);
    ImGui::SliderInt("##brush", &p.brush_px, 1, 60, "brush %d px");
    const bool busy = grabcut_running(s);
    if (busy) ImGui::BeginDisabled();
    if (ImGui::Button("Re-run GrabCut")) start_grabcut(s, {0, 0, 0, 0});
    tooltip("GrabCut from the current mask and the strokes painted since the last box");
    if (busy) ImGui::EndDisabled();
    ImGui::SameLine();
    if (p.mask_undo.empty()) ImGui::BeginDisabled();
    char undo[32];
    std::snprintf(undo, sizeof(undo), "Undo (%zu)", p.mask_undo.size());
    if (ImGui::Button(undo)) undo_mask(s);
    tooltip("Back to the mask before the last stroke, GrabCut run or import");
    if (p.mask_undo.empty()) ImGui::EndDisabled();
    if (busy) {
      ImGui::SameLine();
      ImGui::TextColored(ImVec4(0.95f, 0.8f, 0.3f, 1), "GrabCut running...");
    }
  }
  if (p.save_mask_path.empty()) p.save_mask_path = "mask.png";
  if (path_row("savemask", "save as (PNG)", p.save_mask_path, "Save", "0/255 PNG, written atomically"))
    save_mask_file(s, p.save_mask_path);
}

void draw_keypoints_panel(AppState& s) {
  const PhotoInputs& ph = s.photo;
  KeypointsEdit& p = s.keypoints_edit;
  if (ph.rgb.empty()) {
    ImGui::TextWrapped("Load a photo in the Input step first.");
    error_text(ph.error);
    return;
  }
  if (path_row("kpfile", "OpenPose JSON", s.fit.keypoints, "Import", "BODY_25 or COCO-18; several people: pick one"))
    import_keypoints(s, s.fit.keypoints);
  error_text(p.keypoints_error);
  overlay_controls(s, false);
  PersonKeypoints* pk = current_person(s);
  if (!pk) {
    ImGui::TextDisabled("No keypoints imported");
    return;
  }
  if (p.people.size() > 1) {
    int person = p.person;
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderInt("##person", &person, 0, static_cast<int>(p.people.size()) - 1, "person %d")) select_person(s, person);
    tooltip("The file has several people: the fit uses this one (the largest by default)");
  }
  ImGui::Text("%d of 25 detected (%s)", pk->num_detected(), pk->layout == KeypointLayout::Body25 ? "BODY_25" : "COCO-18");
  ImGui::TextDisabled("Drag a keypoint on the image; pick one to edit it");
  if (p.keypoint_undo.empty()) ImGui::BeginDisabled();
  if (ImGui::Button("Undo")) undo_keypoints(s);
  tooltip("Undo the last drag, removal or placement");
  if (p.keypoint_undo.empty()) ImGui::EndDisabled();
  if (ImGui::BeginListBox("##kps", ImVec2(-1, ImGui::GetTextLineHeightWithSpacing() * 9))) {
    for (int k = 0; k < kBody25Count; ++k) {
      const Keypoint& kp = pk->points[k];
      char label[96];
      if (kp.confidence > 0)
        std::snprintf(label, sizeof(label), "%2d %-14s %6.1f %6.1f  %.2f", k, kBody25Names[k], kp.x, kp.y, kp.confidence);
      else
        std::snprintf(label, sizeof(label), "%2d %-14s missing", k, kBody25Names[k]);
      if (ImGui::Selectable(label, p.selected == k)) {
        p.selected = k;
        p.placing = false;
      }
    }
    ImGui::EndListBox();
  }
  if (p.selected >= 0) {
    const Keypoint& kp = pk->points[p.selected];
    if (kp.confidence > 0) {
      if (ImGui::Button("Set missing (confidence 0)")) set_keypoint(s, p.selected, kp.x, kp.y, 0.0f);
    } else {
      if (ImGui::Button(p.placing ? "Click on the image..." : "Place on the image")) p.placing = !p.placing;
      tooltip("The next click on the image places this keypoint (confidence 1)");
    }
  }
  if (p.save_keypoints_path.empty()) p.save_keypoints_path = "keypoints.json";
  if (path_row("savekp", "save as (OpenPose JSON)", p.save_keypoints_path, "Save", "All people, each in its layout; atomic"))
    save_keypoints_file(s, p.save_keypoints_path);
}

}  // namespace pd::ui
