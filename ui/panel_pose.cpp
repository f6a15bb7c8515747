#include <imgui.h>

#include <cstdio>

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

// The pose-sequence player: a file field, then (once loaded) the timeline: play/pause, step,
// scrub, speed, the frame counter.
void draw_sequence_section(AppState& s, const std::vector<std::string>& preset_names) {
  if (!ImGui::CollapsingHeader("Pose sequence", ImGuiTreeNodeFlags_DefaultOpen)) return;
  SequencePlayback& q = s.sequence;
  if (path_row("sequence", "pose sequence (.npz AMASS, .json)", q.path_field, "Load sequence...",
               "An SMPL-style .npz as AMASS writes it (poses, trans, betas, mocap_framerate) or the app's pose "
               "sequence JSON (pointdrape pose-sequence writes one); Enter or the button loads it"))
    guarded(s, "Loading the pose sequence " + q.path_field, [&] { load_sequence(s, q.path_field); });
  if (ImGui::Button("Preset loop")) {
    guarded(s, "Making a preset loop", [&] {
      std::vector<std::string> names;
      for (const auto& n : preset_names)
        if (n != "t-pose") names.push_back(n);
      set_sequence(s, pose_sequence_preset(names, 60 * static_cast<int>(std::max<size_t>(names.size(), 1))),
                   "preset loop");
    });
  }
  tooltip("A looping sequence through every preset but the T-pose, two seconds each (30 fps)");
  if (!q.error.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.95f, 0.5f, 0.4f, 1));
    ImGui::TextWrapped("%s", q.error.c_str());
    ImGui::PopStyleColor();
  }
  if (q.sequence.frames.empty()) return;
  if (!q.loaded_path.empty()) {
    ImGui::SameLine();
    if (ImGui::Button("Close")) {
      close_sequence(s);
      return;
    }
    tooltip("Forget the sequence (the body keeps the pose it shows)");
  }
  PlaybackClock& c = q.clock;
  ImGui::TextWrapped("%s", q.loaded_path.c_str());
  ImGui::Text("%d frames at %.4g fps (%.1f s)", c.num_frames(), c.fps(), c.duration());

  if (ImGui::Button("|<")) c.seek(0);
  tooltip("First frame");
  ImGui::SameLine();
  if (ImGui::Button("<")) c.step(-1);
  tooltip("Previous frame");
  ImGui::SameLine();
  if (ImGui::Button(c.playing() ? "Pause" : "Play", ImVec2(ImGui::CalcTextSize("Pause").x + 2 * ImGui::GetStyle().FramePadding.x, 0)))
    c.toggle();
  tooltip("Play or pause (the outfit is re-draped for the frames the network keeps up with; others are skipped)");
  ImGui::SameLine();
  if (ImGui::Button(">")) c.step(1);
  tooltip("Next frame");
  ImGui::SameLine();
  bool loop = c.loop();
  if (ImGui::Checkbox("Loop", &loop)) c.set_loop(loop);

  int frame = c.frame();
  ImGui::SetNextItemWidth(-1);
  char label[64];
  std::snprintf(label, sizeof label, "frame %d / %d", frame + 1, c.num_frames());
  if (ImGui::SliderInt("##scrub", &frame, 0, c.num_frames() - 1, label)) c.seek(frame);
  tooltip("Scrub: drag to show any frame");
  float speed = static_cast<float>(c.speed());
  ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x * 0.5f);
  if (ImGui::SliderFloat("speed", &speed, PlaybackClock::kMinSpeed, PlaybackClock::kMaxSpeed, "%.2fx",
                         ImGuiSliderFlags_Logarithmic))
    c.set_speed(speed);
  tooltip("Playback speed, 0.25x to 4x of the sequence's frame rate (Ctrl+click to type)");
  ImGui::SameLine();
  ImGui::Text("%.2f / %.2f s", c.time(), c.duration());
  if (c.playing() && s.outfit.model.status == DrapeModelInfo::Status::Ready && s.view.show_outfit) {
    const double shown_per_s = c.fps() * c.speed();
    ImGui::TextDisabled("outfit re-drapes %.1f/s of %.0f frames/s (%.0f ms each)", s.outfit.drapes_per_s,
                        shown_per_s, s.outfit.last_drape_ms);
    tooltip("While the network is slower than playback the outfit shows the latest frame it could drape; the "
            "frames in between are skipped, never queued");
  }
  if (ImGui::Checkbox("In place", &q.in_place)) q.shown_frame = -1;
  tooltip("Hold the body over the origin: no horizontal translation, height relative to the first frame");
  ImGui::SameLine();
  if (ImGui::Checkbox("Sequence shape", &q.use_shape)) q.shown_frame = -1;
  tooltip("Also take the body shape (betas) from the sequence; off: the Shape sliders' betas");
}

// Presets and per-joint rotations.
void draw_pose_section(AppState& s, const std::vector<std::string>& names) {
  if (!ImGui::CollapsingHeader("Pose", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ImGui::TextUnformatted("Presets");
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

}  // namespace

void draw_pose_panel(AppState& s) {
  static std::vector<std::string> names;  // read once: pose_preset_names() parses assets/poses/presets.json
  static bool listed = false;
  if (!listed) {
    listed = true;
    guarded(s, "Listing pose presets", [&] { names = pose_preset_names(); });
  }
  draw_pose_section(s, names);
  draw_sequence_section(s, names);
}

}  // namespace pd::ui
