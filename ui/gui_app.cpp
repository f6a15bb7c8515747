#include "ui/gui_app.h"

#include <imgui.h>

#include <cstdio>
#include <filesystem>

#include "core/util/error.h"
#include "core/util/hash.h"
#include "ui/app_state.h"
#include "ui/frame_loop.h"

namespace pd::ui {
namespace {

constexpr double kIdleFps = 20.0;        // redraw rate with nothing happening (input redraws at once)
constexpr double kBackgroundFps = 40.0;  // redraw rate while a fit or a drape runs in the background

// Routes pd::log_* into the log panel while the GUI runs (warnings and errors
// also go to stderr); restores the default sink on scope exit.
struct LogSinkGuard {
  explicit LogSinkGuard(AppState& s) {
    set_log_sink([&s](LogLevel level, const std::string& text) {
      s.log.add(level, text);
      if (level >= LogLevel::Warning)
        std::fprintf(stderr, "[%s] %s\n", level == LogLevel::Warning ? "warning" : "error", text.c_str());
    });
  }
  ~LogSinkGuard() { set_log_sink(nullptr); }
};

}  // namespace


uint64_t imgui_frame_hash(int fb_width, int fb_height) {
  Hasher64 f;
  f.word(static_cast<uint64_t>(fb_width) << 32 | static_cast<uint32_t>(fb_height));
  const ImDrawData* d = ImGui::GetDrawData();
  if (!d || !d->Valid) return f.h;
  f.bytes(&d->DisplayPos, sizeof(d->DisplayPos));
  f.bytes(&d->DisplaySize, sizeof(d->DisplaySize));
  f.bytes(&d->FramebufferScale, sizeof(d->FramebufferScale));
  for (int i = 0; i < d->CmdListsCount; ++i) {
    const ImDrawList* l = d->CmdLists[i];
    f.word(static_cast<uint64_t>(l->VtxBuffer.Size) << 32 | static_cast<uint32_t>(l->IdxBuffer.Size));
    f.bytes(l->VtxBuffer.Data, sizeof(ImDrawVert) * static_cast<size_t>(l->VtxBuffer.Size));
    f.bytes(l->IdxBuffer.Data, sizeof(ImDrawIdx) * static_cast<size_t>(l->IdxBuffer.Size));
    for (const ImDrawCmd& c : l->CmdBuffer) {
      f.bytes(&c.ClipRect, sizeof(c.ClipRect));
      f.word(reinterpret_cast<uint64_t>(c.TextureId));
      f.word(static_cast<uint64_t>(c.VtxOffset) << 32 | c.IdxOffset);
      f.word(static_cast<uint64_t>(c.ElemCount) ^ (c.UserCallback ? 1ull << 63 : 0));
    }
  }
  return f.h;
}

double frame_wait_seconds(bool background, double since_frame_start_s) {
  const double period = background ? 1.0 / kBackgroundFps : 1.0 / kIdleFps;
  const double left = period - since_frame_start_s;
  return left > 1e-4 ? left : 0.0;
}

GuiResult run_gui(const GuiOptions& opt) {
  if (opt.headless && opt.frames <= 0) throw_error("GUI options", "headless needs frames > 0 (it has no window to close)");
  AppState s;
  LogSinkGuard sink(s);
  s.state_file = opt.state_file;
  // First launch (no saved UI state, or an empty file): the Input step with the bundled sample
  // photo, mask and keypoints, ready for "Fit a photo". Later launches restore the saved step.
  std::error_code ec;
  const bool first_launch = !s.state_file.empty() && (!std::filesystem::exists(s.state_file, ec) ||
                                                      std::filesystem::file_size(s.state_file, ec) == 0);
  load_state(s);
  if (first_launch) s.current_step = Step::Input;
  if (opt.width > 0 && opt.height > 0) {
    s.window_width = opt.width;
    s.window_height = opt.height;
  }
  if (opt.configure) opt.configure(s);

  const std::unique_ptr<FrameContext> context =
      opt.headless ? open_headless_context(s.window_width, s.window_height)
                   : open_window_context(s.window_width, s.window_height, opt.visible, opt.vsync);
  s.gl_renderer = context->renderer();
  log_info("PointDrape GUI on ", s.gl_renderer, " (OpenGL ", context->version(), ")");
  const GuiResult result = run_frame_loop(*context, s, opt);
  try {
    save_state(s);
  } catch (const std::exception& e) {
    log_warning("could not save the UI state: ", e.what());
  }
  return result;
}

}  // namespace pd::ui
