// The Render step's panel: a still, a turntable or a pose-sequence video of the view as a job
// (ui/render_run.h), and the appearance file behind the live neural render (ui/neural_view.h).
#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>

#include "ui/panels.h"

namespace pd::ui {

namespace {

void draw_appearance(AppState& s) {
  NeuralView& n = s.neural;
  ImGui::TextUnformatted("Appearance file");
  if (path_row("appearance", "look.pt (capture-appearance)", n.appearance_path, "Open",
               "An appearance file: the captured outfit rendered neurally on the current pose and shape, at the "
               "viewport camera"))
    guarded(s, "Opening the appearance", [&] { open_appearance(s, n.appearance_path); });
  const bool ready = n.info.status == NeuralLookInfo::Status::Ready;
  if (!ready) ImGui::BeginDisabled();
  ImGui::Checkbox("Neural render (else points)", &n.enabled);
  tooltip("On: the viewport shows the neural render of the appearance; off: the draped outfit points");
  ImGui::SameLine();
  ImGui::Checkbox("Outfit only", &n.outfit_only);
  tooltip("On: the rendered outfit over the shaded body (the cloth mask); off: the whole rendered person");
  if (!ready) ImGui::EndDisabled();
  ImGui::Checkbox("Use the captured shape", &n.use_captured_shape);
  tooltip("When an appearance loads, set the shape sliders to the body it was captured on");
  ImGui::TextWrapped("%s", neural_status(s).c_str());
}

}  // namespace

void draw_render_panel(AppState& s) {
  if (ImGui::CollapsingHeader("Render", ImGuiTreeNodeFlags_DefaultOpen)) {
    RenderRun& e = s.render;
    const bool running = render_running(s);
    if (running) ImGui::BeginDisabled();
    const char* kinds[] = {"Still (PNG)", "Turntable (MP4)", "Pose sequence (MP4)"};
    if (ImGui::Combo("Kind", &e.kind, kinds, 3)) e.out = render_path_for_kind(e.out, e.kind);
    tooltip("Still: the current view. Turntable: the camera circles the body once. Pose sequence: the body plays a "
            "sequence with the outfit re-draped per frame, seen from the current view");
    int size[2] = {e.width, e.height};
    if (ImGui::InputInt2("Size", size)) {
      e.width = std::clamp(size[0], 16, 8192);
      e.height = std::clamp(size[1], 16, 8192);
      if (e.kind != 0) e.width += e.width % 2, e.height += e.height % 2;
    }
    tooltip("Width and height in pixels (the current view re-framed to this aspect; videos need even sizes)");
    if (e.kind != 0) {
      ImGui::SliderInt("Frames", &e.frames, 2, 600);
      tooltip("Turntable: frames for one turn. Pose sequence: the loop's frames, or at most this many of a file's");
      ImGui::SliderFloat("FPS", &e.fps, 1.0f, 60.0f, "%.0f");
    }
    if (e.kind == 2) {
      ImGui::InputTextWithHint("Sequence", "Pose & Shape's sequence", &e.sequence);
      tooltip("Empty: the pose sequence loaded in Pose & Shape. Else preset names separated by commas (a loop, e.g. "
              "walk,sit) or a pose-sequence file (.npz from AMASS, or .json)");
    }
    const bool neural = neural_active(s);
    if (!neural) ImGui::BeginDisabled();
    ImGui::Checkbox("Neural render", &e.neural);
    if (!neural) ImGui::EndDisabled();
    tooltip("With an appearance open (below): its neural render; else the draped points over the shaded body");
    ImGui::InputText("File", &e.out);
    tooltip("PNG for a still, MP4 for a video (written to a temporary file, renamed when complete)");
    if (ImGui::Button("Render")) guarded(s, "Rendering", [&] {
        e.out = render_path_for_kind(e.out, e.kind);
        start_render(s);
      });
    ImGui::SameLine();
    if (ImGui::Button("Save viewport")) s.save_view_path = render_path_for_kind(e.out, 0);
    tooltip("Write the viewport exactly as shown (PNG)");
    if (running) ImGui::EndDisabled();
    if (running) {
      const JobProgress p = e.job.progress();
      ImGui::ProgressBar(float(p.fraction), ImVec2(-1, 0), p.message.c_str());
      if (ImGui::Button("Cancel")) e.job.cancel();
    } else if (!e.last_summary.empty()) {
      ImGui::TextWrapped("%s", e.last_summary.c_str());
    }
  }
  if (ImGui::CollapsingHeader("Neural render", ImGuiTreeNodeFlags_DefaultOpen)) draw_appearance(s);
}

}  // namespace pd::ui
