#include <imgui.h>
#include <imgui_stdlib.h>

#include <cstdio>

#include "ui/panels.h"

namespace pd::ui {

namespace {

// A video session's frames: play/pause, step, scrub; each frame shows its image, mask, keypoints
// and fitted body (ui/video_timeline.h).
void draw_video_timeline(AppState& s) {
  VideoTimeline& t = s.video;
  if (!t.fit) return;
  ImGui::Separator();
  ImGui::TextUnformatted("Video");
  PlaybackClock& c = t.clock;
  ImGui::Text("%d frames, %d tracked; one shape; code fitted on %zu frames (mask IoU %.2f)", c.num_frames(),
              t.fit->fitted_count(), t.fit->code_frames.size(), t.fit->code_mask_iou);
  tooltip("pointdrape fit-video: the body tracked frame to frame, one shape for the video, one outfit code "
          "fitted on several frames jointly");
  if (ImGui::Button("|<##video")) c.seek(0);
  tooltip("First frame");
  ImGui::SameLine();
  if (ImGui::Button("<##video")) c.step(-1);
  tooltip("Previous frame");
  ImGui::SameLine();
  if (ImGui::Button(c.playing() ? "Pause##video" : "Play##video",
                    ImVec2(ImGui::CalcTextSize("Pause").x + 2 * ImGui::GetStyle().FramePadding.x, 0)))
    c.toggle();
  tooltip("Play the video with its fitted bodies (the outfit re-drapes for the frames the network keeps up with)");
  ImGui::SameLine();
  if (ImGui::Button(">##video")) c.step(1);
  tooltip("Next frame");
  int frame = c.frame();
  ImGui::SetNextItemWidth(-1);
  char label[64];
  std::snprintf(label, sizeof label, "frame %d / %d", frame + 1, c.num_frames());
  if (ImGui::SliderInt("##videoscrub", &frame, 0, c.num_frames() - 1, label)) c.seek(frame);
  tooltip("Scrub: drag to show any frame with its mask, keypoints and fitted body");
  if (!t.message.empty()) ImGui::TextWrapped("%s", t.message.c_str());
}

}  // namespace

void draw_session_panel(AppState& s) {
  SessionView& v = s.session;
  PhotoOverlays& ov = s.overlays;
  if (!ImGui::CollapsingHeader("Fit session", ImGuiTreeNodeFlags_DefaultOpen)) return;
  static std::string dir;
  if (dir.empty()) dir = v.dir;
  ImGui::SetNextItemWidth(-1);
  const bool enter = ImGui::InputTextWithHint("##session", "session folder (written by pointdrape fit --out DIR)", &dir,
                                              ImGuiInputTextFlags_EnterReturnsTrue);
  if (ImGui::Button("Open session") || enter) {
    if (!guarded(s, "Opening the fit session " + dir, [&] { open_session(s, dir); })) v.error = s.modal_message;
  }
  tooltip("Open a folder written by `pointdrape fit`: the photo through the fitted camera, the cloth mask, the "
          "keypoints, the fitted body and outfit. Same as `pointdrape --session DIR`");
  if (!v.error.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.95f, 0.5f, 0.4f, 1));
    ImGui::TextWrapped("%s", v.error.c_str());
    ImGui::PopStyleColor();
  }
  if (v.dir.empty()) {
    ImGui::TextDisabled("No session open");
    return;
  }
  ImGui::TextWrapped("%s", v.dir.c_str());
  ImGui::Text("%dx%d image, %zu keypoints, %zu fitted points", ov.image_width, ov.image_height, ov.keypoints_px.size() / 3,
              v.fitted_points.size() / 3);
  ImGui::Text("mask IoU %.3f, keypoint error %.1f px", v.mask_iou, v.reproj_px);
  tooltip("From the fit: IoU of the projected visible outfit points' coverage with the cloth mask, and the mean "
          "keypoint reprojection error in original-image pixels");
  if (v.model_source.rfind("untrained:", 0) == 0)
    ImGui::TextDisabled("fitted with an untrained test network; re-draped with the loaded model");
  ImGui::Checkbox("Image view", &s.view.image_view);
  tooltip("Look through the session camera at the photo (off: the orbit camera)");
  ImGui::SameLine();
  ImGui::Checkbox("Photo", &ov.show_image);
  ImGui::Checkbox("Mask", &ov.show_mask);
  tooltip("The cloth mask the outfit was fitted to (green)");
  ImGui::SameLine();
  ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x - ImGui::CalcTextSize("alpha").x);
  ImGui::SliderFloat("alpha", &ov.mask_alpha, 0.0f, 1.0f, "%.2f");
  tooltip("Opacity of the mask overlay");
  ImGui::Checkbox("Keypoints", &ov.show_keypoints);
  tooltip("The 2D keypoints the body was fitted to (magenta)");
  draw_video_timeline(s);
  if (!v.code.empty() && ImGui::Button("Back to the fitted pose")) {
    s.params = v.body;
    s.preset.clear();
    sync_euler_from_params(s);
    s.pose_dirty = true;
  }
  tooltip("The fitted pose and shape; the Pose & Shape step retargets the outfit (same code, re-draped live)");
}

}  // namespace pd::ui
