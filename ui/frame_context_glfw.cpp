// The frame loop's context in a GLFW window (render::Window) with ImGui's GLFW platform backend.
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>

#include "render/context.h"
#include "render/framebuffer.h"
#include "render/gl.h"
#include "ui/frame_context.h"

namespace pd::ui {
namespace {

class WindowContext : public FrameContext {
 public:
  WindowContext(int width, int height, bool visible, bool vsync) : window_(width, height, "PointDrape", visible) {
    window_.set_vsync(vsync);
  }
  std::string renderer() const override { return window_.renderer(); }
  std::string version() const override { return window_.version(); }
  float content_scale() const override {
    float xs = 1.0f, ys = 1.0f;
    glfwGetWindowContentScale(window_.handle(), &xs, &ys);
    return xs;
  }
  void init_imgui_platform() override { ImGui_ImplGlfw_InitForOpenGL(window_.handle(), true); }
  void shutdown_imgui_platform() override { ImGui_ImplGlfw_Shutdown(); }
  bool should_close() const override { return window_.should_close(); }
  void poll_events() override { glfwPollEvents(); }
  void wait_events(double timeout_s) override { glfwWaitEventsTimeout(timeout_s); }
  void new_frame() override { ImGui_ImplGlfw_NewFrame(); }
  void framebuffer_size(int& w, int& h) const override { window_.framebuffer_size(w, h); }
  void window_size(int& w, int& h) const override { window_.window_size(w, h); }
  void bind_frame_target() override { glBindFramebuffer(GL_FRAMEBUFFER, 0); }
  bool draws_to_default_framebuffer() const override { return true; }
  bool take_refresh_request() override { return window_.take_refresh_request(); }
  render::RgbaImage read_frame() override {
    int w = 0, h = 0;
    window_.framebuffer_size(w, h);
    glReadBuffer(GL_BACK);
    return render::read_pixels(0, 0, w, h);
  }
  void present() override { window_.swap_buffers(); }

 private:
  render::Window window_;
};

}  // namespace

std::unique_ptr<FrameContext> open_window_context(int width, int height, bool visible, bool vsync) {
  return std::make_unique<WindowContext>(width, height, visible, vsync);
}

}  // namespace pd::ui
