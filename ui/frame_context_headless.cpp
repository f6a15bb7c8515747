// The frame loop's context without a window: EGL surfaceless (no X) drawing into an offscreen
// framebuffer. ImGui runs without a platform backend: the display size and time step are set
// here, the mouse is outside the window and no key is down.
#include <imgui.h>

#include <cfloat>
#include <chrono>
#include <thread>

#include "core/util/error.h"
#include "render/context.h"
#include "render/framebuffer.h"
#include "ui/frame_context.h"

namespace pd::ui {
namespace {

class HeadlessContext : public FrameContext {
 public:
  HeadlessContext(int width, int height) : context_(render::create_headless_context()) {
    framebuffer_ = std::make_unique<render::Framebuffer>(width, height, 1);
  }
  ~HeadlessContext() override {
    framebuffer_.reset();  // while the context is current
  }
  std::string renderer() const override { return context_->renderer(); }
  std::string version() const override { return context_->version(); }
  float content_scale() const override { return 1.0f; }
  void init_imgui_platform() override {
    ImGuiIO& io = ImGui::GetIO();
    io.BackendPlatformName = "pointdrape_headless";
    io.KeyMap[ImGuiKey_Space] = ' ';  // keyboard navigation wants Space mapped; no key is ever down
    last_ = clock::now();
  }
  void shutdown_imgui_platform() override { ImGui::GetIO().BackendPlatformName = nullptr; }
  bool should_close() const override { return false; }
  void poll_events() override {}
  void wait_events(double timeout_s) override {
    if (timeout_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
  }
  void new_frame() override {
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(static_cast<float>(framebuffer_->width()), static_cast<float>(framebuffer_->height()));
    io.DisplayFramebufferScale = ImVec2(1.0f, 1.0f);
    const auto now = clock::now();
    const float dt = std::chrono::duration<float>(now - last_).count();
    io.DeltaTime = dt > 0.0f ? dt : 1.0f / 60.0f;
    last_ = now;
    io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX);
  }
  void framebuffer_size(int& w, int& h) const override {
    w = framebuffer_->width();
    h = framebuffer_->height();
  }
  void window_size(int& w, int& h) const override { framebuffer_size(w, h); }
  void bind_frame_target() override { framebuffer_->bind(); }
  bool draws_to_default_framebuffer() const override { return false; }
  bool take_refresh_request() override { return false; }
  render::RgbaImage read_frame() override { return framebuffer_->read(); }
  void present() override { glFlush(); }

 private:
  using clock = std::chrono::steady_clock;
  std::unique_ptr<render::GlContext> context_;
  std::unique_ptr<render::Framebuffer> framebuffer_;
  clock::time_point last_ = clock::now();
};

}  // namespace

std::unique_ptr<FrameContext> open_headless_context(int width, int height) {
  return std::make_unique<HeadlessContext>(width, height);
}

}  // namespace pd::ui
