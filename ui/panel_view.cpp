#include <imgui.h>

#include "ui/panels.h"

namespace pd::ui {

void draw_view_panel(AppState& s) {
  if (!ImGui::CollapsingHeader("View", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ViewOptions& v = s.view;
  ImGui::Checkbox("Body", &v.show_body);
  tooltip("Show the body mesh (shortcut: B)");
  ImGui::SameLine();
  ImGui::Checkbox("Colour by part", &v.color_body_by_part);
  tooltip("Colour the body mesh by its part labels (head, hands, feet, arms, legs, torso)");
  ImGui::Checkbox("Points", &v.show_points);
  tooltip("Show the 8192 drape points of the posed body: the draping network's input (shortcut: P)");
  ImGui::SameLine();
  ImGui::Checkbox("Skeleton", &v.show_skeleton);
  tooltip("Show the joints and bones (left side red, right side blue) (shortcut: K)");
  ImGui::SliderFloat("Point size", &v.point_size_px, 1.0f, 16.0f, "%.1f px");
  tooltip("Diameter of each point splat on screen, in pixels");
  int coloring = static_cast<int>(v.point_coloring);
  const char* names[] = {"uniform", "by index", "by body part"};
  if (ImGui::Combo("Point colour", &coloring, names, 3)) v.point_coloring = static_cast<render::PointColoring>(coloring);
  tooltip("Uniform colour, a colour ramp over the point index (shows the fixed point order), or the body part");
  ImGui::ColorEdit3("Background", v.background.data(), ImGuiColorEditFlags_NoInputs);
  tooltip("Viewport background colour");

  ImGui::TextUnformatted("Camera");
  auto view_button = [&](const char* label, float yaw, float pitch, const char* tip) {
    if (ImGui::Button(label)) {
      s.camera.yaw_deg = yaw;
      s.camera.pitch_deg = pitch;
    }
    tooltip(tip);
  };
  view_button("Front", 0, 0, "Look at the body's front (shortcut: 1)");
  ImGui::SameLine();
  view_button("Left", 90, 0, "Look at the body's left side (shortcut: 3)");
  ImGui::SameLine();
  view_button("Back", 180, 0, "Look at the body's back");
  ImGui::SameLine();
  view_button("Top", 0, 89, "Look from above (shortcut: 7)");
  if (ImGui::Button("Frame body")) s.frame_camera = true;
  tooltip("Fit the body into the view (shortcut: F)");
  ImGui::SameLine();
  bool spin = s.turntable_deg_per_s > 0.0f;
  if (ImGui::Checkbox("Turntable", &spin)) s.turntable_deg_per_s = spin ? 30.0f : 0.0f;
  tooltip("Orbit the camera around the body continuously (30 degrees per second)");
  ImGui::SliderFloat("Field of view", &s.camera.fov_y_deg, 10.0f, 90.0f, "%.0f\xc2\xb0");
  tooltip("Vertical field of view of the viewport camera");
  ImGui::TextDisabled("Drag: orbit   right/middle drag: pan   wheel: zoom");
  const float ms = shown_frame_ms(s);
  ImGui::Text("Frame time %.2f ms (%.0f fps)", ms, ms > 0 ? 1000.0f / ms : 0.0f);
  tooltip("CPU time of one whole frame (UI + viewport), smoothed");
}

}  // namespace pd::ui
