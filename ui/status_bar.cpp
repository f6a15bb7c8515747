#include <imgui.h>

#include "ui/panels.h"

namespace pd::ui {
namespace {
ImVec4 level_colour(LogLevel l) {
  switch (l) {
    case LogLevel::Debug: return ImVec4(0.6f, 0.6f, 0.6f, 1);
    case LogLevel::Info: return ImVec4(0.85f, 0.85f, 0.85f, 1);
    case LogLevel::Warning: return ImVec4(0.95f, 0.8f, 0.3f, 1);
    case LogLevel::Error: return ImVec4(0.95f, 0.4f, 0.35f, 1);
  }
  return ImVec4(1, 1, 1, 1);
}
}  // namespace

float shown_frame_ms(AppState& s) {
  const double now = ImGui::GetTime();
  if (s.frame_ms_shown_at < 0 || s.frame_ms_shown <= 0.0f || now - s.frame_ms_shown_at >= 0.5) {
    s.frame_ms_shown = s.frame_ms;
    s.frame_ms_shown_at = now;
  }
  return s.frame_ms_shown;
}

void draw_status_bar(AppState& s, float x, float y, float w, float h) {
  ImGui::SetNextWindowPos(ImVec2(x, y));
  ImGui::SetNextWindowSize(ImVec2(w, h));
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoMove |
                                 ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoScrollbar |
                                 ImGuiWindowFlags_NoBringToFrontOnFocus | ImGuiWindowFlags_NoSavedSettings;
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(6, 3));
  ImGui::Begin("##status", nullptr, flags);
  ImGui::PopStyleVar();
  if (ImGui::SmallButton(s.log_open ? "Log v" : "Log ^")) s.log_open = !s.log_open;
  tooltip("Show or hide the log (shortcut: L)");
  ImGui::SameLine();
  for (Job* job : {&s.body_job, &s.fit.job}) {
    if (!job->running()) continue;
    const JobProgress p = job->progress();
    ImGui::TextUnformatted((job->name() + "...").c_str());
    ImGui::SameLine();
    ImGui::ProgressBar(static_cast<float>(p.fraction), ImVec2(120, 0));
    ImGui::SameLine();
    if (p.eta_s >= 0) {
      ImGui::Text("%.0f s left", p.eta_s);
      ImGui::SameLine();
    }
    if (job == &s.fit.job && ImGui::SmallButton("Cancel")) cancel_fit(s);
    if (job == &s.fit.job) ImGui::SameLine();
  }
  const LogLine last = s.log.last();
  char right[96];
  const float ms = shown_frame_ms(s);
  std::snprintf(right, sizeof(right), "%.2f ms  %.0f fps", ms, ms > 0 ? 1000.0f / ms : 0.0f);
  const float right_x = w - ImGui::CalcTextSize(right).x - 12;
  // The last log line is clipped before the frame time (the full line is in the log and its tooltip).
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  ImGui::PushClipRect(p0, ImVec2(x + right_x - 10, p0.y + ImGui::GetFrameHeight()), true);
  ImGui::TextColored(level_colour(last.level), "%s", last.text.c_str());
  ImGui::PopClipRect();
  if (!last.text.empty()) tooltip(last.text.c_str());
  ImGui::SameLine(right_x);
  ImGui::TextUnformatted(right);
  tooltip("Wall time per frame of the UI loop (smoothed) and the resulting frame rate; frames that would show "
          "the same pixels are not redrawn");
  if (s.log_open) {
    ImGui::Separator();
    ImGui::BeginChild("##log", ImVec2(0, 0), false, ImGuiWindowFlags_HorizontalScrollbar);
    const auto lines = s.log.lines();
    ImGuiListClipper clipper;
    clipper.Begin(static_cast<int>(lines.size()));
    while (clipper.Step())
      for (int i = clipper.DisplayStart; i < clipper.DisplayEnd; ++i)
        ImGui::TextColored(level_colour(lines[i].level), "%s", lines[i].text.c_str());
    static size_t seen = 0;
    if (s.log.count() != seen) {
      seen = s.log.count();
      ImGui::SetScrollHereY(1.0f);
    }
    ImGui::EndChild();
  }
  ImGui::End();
}

}  // namespace pd::ui
