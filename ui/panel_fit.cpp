#include <imgui.h>
#include <imgui_stdlib.h>

#include <cfloat>
#include <cstdio>

#include "ui/panels.h"

namespace pd::ui {

void draw_fit_panel(AppState& s) {
  FitRun& f = s.fit;
  if (!ImGui::CollapsingHeader("Fit a photo", ImGuiTreeNodeFlags_DefaultOpen)) return;
  const bool running = fit_running(s);
  if (running) ImGui::BeginDisabled();
  auto path_field = [](const char* id, const char* hint, std::string& value, const char* tip) {
    ImGui::SetNextItemWidth(-1);
    ImGui::InputTextWithHint(id, hint, &value);
    tooltip(tip);
  };
  draw_photo_inputs(s);
  path_field("##out", "session folder (default: <state dir>/last_fit)", f.out_dir,
             "The fit session is written here at the end and then opened (photo, mask, keypoints, fit)");
  if (ImGui::Button("Fit body + outfit")) guarded(s, "Starting the fit", [&] { start_fit(s); });
  tooltip("Body fit (SMPLify-style: pose, shape, camera) then outfit-code fit to the mask, on a worker thread; "
          "the body and the outfit points update live");
  if (running) ImGui::EndDisabled();
  if (running) {
    ImGui::SameLine();
    if (ImGui::Button("Cancel")) cancel_fit(s);
    const JobProgress p = s.fit.job.progress();
    ImGui::ProgressBar(static_cast<float>(p.fraction), ImVec2(-1, 0), p.message.empty() ? nullptr : p.message.c_str());
  }
  if (ImGui::TreeNode("Fit a video")) {
    if (running) ImGui::BeginDisabled();
    path_field("##video", "video file (MP4/AVI/MOV) or image folder", f.video,
               "The video to track: a file OpenCV reads, or a folder of frames named by number");
    path_field("##vmasks", "folder of cloth masks (by frame number)", f.video_masks,
               "Cloth masks matched to the frames by the number in their names");
    path_field("##vkeypoints", "folder of OpenPose keypoints", f.video_keypoints,
               "OpenPose output: <name>_<12-digit frame>_keypoints.json per frame");
    path_field("##vframes", "frames first:last:stride (default: all)", f.video_frames,
               "Which frames: e.g. 0:119:2 (every second frame of the first 120)");
    ImGui::Checkbox("Propagate masks", &f.video_propagate);
    tooltip("Frames without a mask file get one propagated from the nearest frame that has one (GrabCut)");
    if (ImGui::Button("Fit the video")) guarded(s, "Starting the video fit", [&] { start_video_fit(s); });
    tooltip("One shape for the video, a pose and camera per frame (each from the previous one), then the outfit "
            "code on several frames; the session opens with its timeline at the end");
    if (running) ImGui::EndDisabled();
    ImGui::TreePop();
  }
  if (!f.body_loss.empty()) {
    char label[64];
    std::snprintf(label, sizeof(label), "body %.3g", f.body_loss.back());
    ImGui::PlotLines("##bodyloss", f.body_loss.data(), static_cast<int>(f.body_loss.size()), 0, label, FLT_MAX,
                     FLT_MAX, ImVec2(-1, 50));
    tooltip("Body-fit loss per published state (camera stage, then the four SMPLify stages)");
  }
  if (!f.outfit_loss.empty()) {
    char label[64];
    std::snprintf(label, sizeof(label), "outfit %.3g  (%d/%d)", f.outfit_loss.back(), f.outfit_iteration,
                  f.outfit_total);
    ImGui::PlotLines("##outfitloss", f.outfit_loss.data(), static_cast<int>(f.outfit_loss.size()), 0, label, FLT_MAX,
                     FLT_MAX, ImVec2(-1, 50));
    tooltip("Outfit-fit loss (2D Chamfer of the visible points to the mask) per iteration");
    ImGui::TextDisabled("%ld outfit updates, %.1f/s", f.outfit_updates, f.outfit_updates_per_s);
  }
}

}  // namespace pd::ui
