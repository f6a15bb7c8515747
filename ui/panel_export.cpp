// The Export step's panel: format, pose, frames, colours, output file, Export (see ui/export.h).
#include <imgui.h>
#include <imgui_stdlib.h>

#include "core/body/body.h"
#include "ui/panels.h"

namespace pd::ui {

void draw_export_panel(AppState& s) {
  if (!ImGui::CollapsingHeader("Export", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ExportRun& e = s.exporter;
  if (s.session.dir.empty()) {
    ImGui::TextWrapped("Open a fit session first (Input step, File > Open session, or --session DIR).");
    ImGui::BeginDisabled();
  } else {
    ImGui::TextWrapped("Session: %s", s.session.dir.c_str());
  }
  const bool running = export_running(s);
  if (running) ImGui::BeginDisabled();
  const char* formats[] = {"PLY points (normals, colours)", "OBJ mesh (Poisson)", "glTF binary (.glb)"};
  if (ImGui::Combo("Format", &e.format, formats, 3)) e.out = export_path_for_format(e.out, e.format);
  tooltip("PLY: the outfit points with normals and colours. OBJ: a triangle mesh reconstructed from the points. "
          "glb: the skinned body, the points and the mesh, with an animation when Frames > 1");
  const std::string shown = e.pose.empty() ? "fitted pose" : e.pose;
  if (ImGui::BeginCombo("Pose", shown.c_str())) {
    if (ImGui::Selectable("fitted pose", e.pose.empty())) e.pose.clear();
    for (const std::string& name : pose_preset_names())
      if (ImGui::Selectable(name.c_str(), e.pose == name)) e.pose = name;
    ImGui::EndCombo();
  }
  tooltip("The pose the outfit is re-draped on (the session's shape is kept)");
  if (e.format == 2) {
    const bool have_sequence = !s.sequence.loaded_path.empty();
    if (!have_sequence) e.use_sequence = false;
    if (!have_sequence) ImGui::BeginDisabled();
    ImGui::Checkbox("Animate the loaded pose sequence", &e.use_sequence);
    if (!have_sequence) ImGui::EndDisabled();
    tooltip("glb: the pose sequence of the Pose & Shape step, every frame (at its own frame rate) with the outfit "
            "re-draped, on the fitted shape");
    if (e.use_sequence) ImGui::BeginDisabled();
    ImGui::SliderInt("Frames", &e.frames, 1, 120);
    tooltip("glb: an animation from the rest pose to the pose, the outfit re-draped per frame");
    ImGui::SliderFloat("FPS", &e.fps, 1.0f, 60.0f, "%.0f");
    if (e.use_sequence) ImGui::EndDisabled();
  }
  ImGui::InputText("Appearance", &e.appearance);
  tooltip("An appearance file (.pt from capture-appearance): point colours from its neural render. "
          "Empty: the garment class colour");
  ImGui::InputText("File", &e.out);
  tooltip("Output file (relative paths are relative to the working directory); written atomically");
  if (ImGui::Button("Export")) guarded(s, "Exporting", [&] { start_export(s); });
  if (running) ImGui::EndDisabled();
  if (s.session.dir.empty()) ImGui::EndDisabled();
  if (running) {
    const JobProgress p = e.job.progress();
    ImGui::ProgressBar(float(p.fraction), ImVec2(-1, 0), p.message.c_str());
    if (ImGui::Button("Cancel")) e.job.cancel();
  } else if (!e.last_summary.empty()) {
    ImGui::TextWrapped("Written %s", e.last_summary.c_str());
  }
}

}  // namespace pd::ui
