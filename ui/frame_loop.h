// The GUI's frame loop over a FrameContext (a GLFW window or EGL headless): ImGui set up on the
// context, the start-up actions of GuiOptions (dataset, session, body), then per frame: pacing
// (wait for input until the next frame is due), the steps' updates, the panels and the
// viewport, the skip of frames that would draw the same pixels, the raw GL of the panels'
// backgrounds, the screenshot read-back, present.
#pragma once
#include "ui/frame_context.h"
#include "ui/gui_app.h"

namespace pd::ui {

struct AppState;

// Runs until the context closes, s.quit, or opt.frames counted frames; then opt.on_exit, and
// the body load and the fit are stopped. `s` is loaded and configured by the caller.
GuiResult run_frame_loop(FrameContext& context, AppState& s, const GuiOptions& opt);

}  // namespace pd::ui
