// The Appearance step's panel: capture the open session's outfit look as a job
// (ui/appearance_run.h), the trainer's latest render next to its target, the loss and SSIM.
#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cfloat>
#include <cstdint>
#include <cstdio>
#include <memory>

#include "render/gpu_buffer.h"
#include "ui/panels.h"

namespace pd::ui {

namespace {

// The preview's two textures: made and deleted on the UI thread while the GL context lives
// (release_panel_textures at the end of the frame loop).
struct PreviewTextures {
  render::GpuTexture render, target;
  unsigned long version = ~0ul;
};
std::unique_ptr<PreviewTextures>& preview_textures() {
  static std::unique_ptr<PreviewTextures> t;
  return t;
}

std::vector<uint8_t> rgba_of(const ImageU8& im) {
  std::vector<uint8_t> out(size_t(im.width) * im.height * 4, 255);
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x)
      for (int c = 0; c < 3; ++c) out[(size_t(y) * im.width + x) * 4 + c] = im.at(x, y, std::min(c, im.channels - 1));
  return out;
}

void draw_preview(AppState& s) {
  AppearanceRun& a = s.appearance;
  if (a.render.empty() || a.target.empty()) return;
  auto& tex = preview_textures();
  if (!tex) tex = std::make_unique<PreviewTextures>();
  if (tex->version != a.preview_version) {
    tex->render.set(a.render.width, a.render.height, rgba_of(a.render));
    tex->target.set(a.target.width, a.target.height, rgba_of(a.target));
    tex->version = a.preview_version;
  }
  const float w = std::max(64.0f, (ImGui::GetContentRegionAvail().x - ImGui::GetStyle().ItemSpacing.x) * 0.5f);
  const float h = w * float(a.render.height) / float(std::max(1, a.render.width));
  ImGui::BeginGroup();
  ImGui::TextUnformatted("Render");
  ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(tex->render.upload_and_id())), ImVec2(w, h));
  ImGui::EndGroup();
  tooltip("The renderer's output for the first frame of the latest training batch");
  ImGui::SameLine();
  ImGui::BeginGroup();
  ImGui::TextUnformatted("Target");
  ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(tex->target.upload_and_id())), ImVec2(w, h));
  ImGui::EndGroup();
  tooltip("The same frame of the capture (augmented like the render, over the batch's background colour)");
}

}  // namespace

void release_panel_textures() { preview_textures().reset(); }

void draw_appearance_panel(AppState& s) {
  if (!ImGui::CollapsingHeader("Capture the appearance", ImGuiTreeNodeFlags_DefaultOpen)) return;
  AppearanceRun& a = s.appearance;
  const bool running = appearance_running(s);
  if (running) ImGui::BeginDisabled();
  ImGui::InputTextWithHint("Session", s.session.dir.empty() ? "open or fit a session first" : s.session.dir.c_str(),
                           &a.session);
  tooltip("The fit session to capture (a photo's or a video's); empty: the session open now");
  std::string out_hint;
  try {
    out_hint = appearance_out(s);
  } catch (const std::exception&) {
    out_hint = "<session>.appearance.pt";
  }
  ImGui::InputTextWithHint("Appearance file", out_hint.c_str(), &a.out);
  tooltip("Where the captured appearance goes (.pt); empty: beside the session folder");
  ImGui::SliderInt("Iterations", &a.iterations, 50, 6000);
  tooltip("Training steps from the shipped renderer prior: a few hundred give a first look, 3000 the full capture");
  ImGui::SliderInt("Frame width", &a.size, 64, 512);
  tooltip("Training frames are resized to this width (the render's size)");
  ImGui::SliderInt("Video frames", &a.frames, 1, 120);
  tooltip("For a video session: at most this many of its fitted frames, evenly spread");
  ImGui::Checkbox("Show it when done", &a.open_when_done);
  tooltip("Open the captured appearance in the viewport's neural render when the capture ends");
  bool have_session = true;
  try {
    (void)appearance_session(s);
  } catch (const std::exception&) {
    have_session = false;
  }
  if (!have_session) ImGui::BeginDisabled();
  if (ImGui::Button("Capture")) guarded(s, "Capturing the appearance", [&] { start_appearance(s, false); });
  tooltip("A capture folder from the session (frames cut to the body crop, person masks by GrabCut), then the "
          "descriptors and the renderer trained on it");
  const bool can_resume = appearance_can_resume(s);
  ImGui::SameLine();
  if (!can_resume) ImGui::BeginDisabled();
  if (ImGui::Button("Resume")) guarded(s, "Resuming the capture", [&] { start_appearance(s, true); });
  if (!can_resume) ImGui::EndDisabled();
  tooltip("Continue a cancelled capture from its checkpoint (<appearance file>.ckpt)");
  if (!have_session) ImGui::EndDisabled();
  if (running) ImGui::EndDisabled();
  if (running) {
    const JobProgress p = a.job.progress();
    ImGui::ProgressBar(float(p.fraction), ImVec2(-1, 0), p.message.c_str());
    if (ImGui::Button("Cancel")) cancel_appearance(s);
    tooltip("Stop the capture; what it learnt is kept in a checkpoint that Resume continues from");
  }
  if (a.iteration > 0) ImGui::Text("Iteration %d of %d", a.iteration, a.total);
  if (!a.loss.empty()) {
    char label[64];
    std::snprintf(label, sizeof label, "loss %.4f", a.loss.back());
    ImGui::PlotLines("Loss", a.loss.data(), int(a.loss.size()), 0, label, 0.0f, FLT_MAX, ImVec2(0, 60));
    std::snprintf(label, sizeof label, "SSIM %.3f", a.ssim.back());
    ImGui::PlotLines("SSIM", a.ssim.data(), int(a.ssim.size()), 0, label, 0.0f, 1.0f, ImVec2(0, 60));
    tooltip("SSIM of the shown render against its target");
    if (a.heldout_ssim >= 0) ImGui::Text("Held-out SSIM %.3f", a.heldout_ssim);
  }
  draw_preview(s);
  if (!a.last_summary.empty()) ImGui::TextWrapped("%s", a.last_summary.c_str());
}

}  // namespace pd::ui
