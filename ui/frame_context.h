// What the GUI's frame loop (ui/frame_loop.h) needs of a window: events, ImGui's platform side
// (display size, time step, input), the frame's draw target, reading back what was drawn and
// presenting it. Two implementations: a GLFW window (the app, and the GUI tests under xvfb) and
// EGL surfaceless with an offscreen framebuffer (headless GUI tests, no X; no input).
#pragma once
#include <memory>
#include <string>

#include "render/image.h"

namespace pd::ui {

class FrameContext {
 public:
  virtual ~FrameContext() = default;
  virtual std::string renderer() const = 0;  // GL_RENDERER
  virtual std::string version() const = 0;   // GL_VERSION
  // Framebuffer pixels per window unit the fonts and the style are scaled by (>= 1 on HiDPI).
  virtual float content_scale() const = 0;
  // ImGui's platform side, between ImGui::CreateContext and ImGui_ImplOpenGL3_Init / after
  // ImGui_ImplOpenGL3_Shutdown.
  virtual void init_imgui_platform() = 0;
  virtual void shutdown_imgui_platform() = 0;
  virtual bool should_close() const = 0;  // the user closed the window
  virtual void poll_events() = 0;
  virtual void wait_events(double timeout_s) = 0;  // returns at the first input or after timeout_s
  // ImGui's per-frame platform update (io.DisplaySize, DeltaTime, mouse and keys), before ImGui::NewFrame.
  virtual void new_frame() = 0;
  virtual void framebuffer_size(int& w, int& h) const = 0;  // pixels
  virtual void window_size(int& w, int& h) const = 0;       // window units (saved in the UI state)
  // Binds the framebuffer a frame is drawn into (the window's back buffer / the offscreen target).
  virtual void bind_frame_target() = 0;
  // True when the frame target is framebuffer 0 (render::FrameCache blits its kept frame there).
  virtual bool draws_to_default_framebuffer() const = 0;
  // True once after the system asked for the contents to be redrawn (exposed, resized).
  virtual bool take_refresh_request() = 0;
  // The frame drawn so far into the frame target, rows top to bottom (call before present()).
  virtual render::RgbaImage read_frame() = 0;
  virtual void present() = 0;  // shows the frame (swap buffers)
};

// A GLFW window of width x height with an OpenGL 3.3 core context (pd::Error when no display).
std::unique_ptr<FrameContext> open_window_context(int width, int height, bool visible, bool vsync);
// EGL surfaceless (render::create_headless_context) drawing into a width x height offscreen
// framebuffer; no events (should_close is false, wait_events sleeps). pd::Error when EGL fails.
std::unique_ptr<FrameContext> open_headless_context(int width, int height);

}  // namespace pd::ui
