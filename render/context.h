// OpenGL 3.3 core contexts: a GLFW window (GUI, xvfb) or EGL surfaceless
// (headless: EGL_PLATFORM_SURFACELESS_MESA, no X needed; draws into a Framebuffer).
#pragma once
#include <memory>
#include <string>

struct GLFWwindow;

namespace pd::render {

class GlContext {
 public:
  virtual ~GlContext() = default;
  virtual void make_current() = 0;
  virtual bool headless() const = 0;
  std::string renderer() const;  // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string version() const;   // GL_VERSION
};

// Throws pd::Error saying which EGL step failed (no Mesa EGL, no surfaceless platform...).
std::unique_ptr<GlContext> create_headless_context();

class Window : public GlContext {
 public:
  // Throws pd::Error when GLFW cannot open a display or a 3.3 core context.
  Window(int width, int height, const std::string& title, bool visible = true);
  ~Window() override;
  void make_current() override;
  bool headless() const override { return false; }
  GLFWwindow* handle() const { return window_; }
  bool should_close() const;
  void request_close();
  void swap_buffers();
  void set_vsync(bool on);
  void framebuffer_size(int& w, int& h) const;
  void window_size(int& w, int& h) const;
  // True once after the system asked for the window's contents to be redrawn (exposed,
  // resized): a loop that skips unchanged frames must draw the next one.
  bool take_refresh_request();
  // Sets the window icon from an RGBA8 image (rows top to bottom).
  void set_icon(int width, int height, const unsigned char* rgba);

 private:
  GLFWwindow* window_ = nullptr;
  unsigned long refresh_seen_ = 0;
};

}  // namespace pd::render
