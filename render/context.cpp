#include "render/context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLFW/glfw3.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <mutex>

#include "core/util/error.h"
#include "core/util/log.h"
#include "render/gl.h"

namespace pd::render {

std::string GlContext::renderer() const {
  const GLubyte* s = glGetString(GL_RENDERER);
  return s ? reinterpret_cast<const char*>(s) : "";
}
std::string GlContext::version() const {
  const GLubyte* s = glGetString(GL_VERSION);
  return s ? reinterpret_cast<const char*>(s) : "";
}

// ---------------------------------------------------------------- EGL headless
namespace {

std::string egl_error_name(EGLint e) {
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return "EGL error " + std::to_string(e);
  }
}

class EglContext : public GlContext {
 public:
  EglContext() {
    const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!client_ext || !std::strstr(client_ext, "EGL_MESA_platform_surfaceless"))
      throw_error("EGL", "EGL_MESA_platform_surfaceless is not available (install libegl-mesa0)");
    auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_display) throw_error("EGL", "eglGetPlatformDisplayEXT not found");
    display_ = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display_ == EGL_NO_DISPLAY) throw_error("EGL", "no surfaceless display: " + egl_error_name(eglGetError()));
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display_, &major, &minor))
      throw_error("EGL", "eglInitialize failed: " + egl_error_name(eglGetError()));
    if (!eglBindAPI(EGL_OPENGL_API)) throw_error("EGL", "desktop OpenGL API not available");
    // EGL_SURFACE_TYPE defaults to EGL_WINDOW_BIT, which a surfaceless display has none of.
    EGLConfig config = nullptr;
    EGLint n = 0;
    for (EGLint surface_type : {EGLint(EGL_PBUFFER_BIT), EGLint(0)}) {
      const EGLint config_attribs[] = {EGL_SURFACE_TYPE, surface_type, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                       EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_NONE};
      if (eglChooseConfig(display_, config_attribs, &config, 1, &n) && n > 0) break;
    }
    if (n < 1) throw_error("EGL", "no OpenGL-capable config: " + egl_error_name(eglGetError()));
    const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, ctx_attribs);
    if (context_ == EGL_NO_CONTEXT)
      throw_error("EGL", "cannot create an OpenGL 3.3 core context: " + egl_error_name(eglGetError()));
    make_current();
    log_debug("EGL headless context: ", renderer(), " / ", version());
  }
  ~EglContext() override {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
    // eglTerminate is not called: the display is shared process-wide by Mesa and
    // terminating it would break another headless context still alive.
  }
  void make_current() override {
    if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
      throw_error("EGL", "eglMakeCurrent (surfaceless) failed: " + egl_error_name(eglGetError()));
  }
  bool headless() const override { return true; }

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace

std::unique_ptr<GlContext> create_headless_context() { return std::make_unique<EglContext>(); }

// ---------------------------------------------------------------- GLFW window
namespace {
std::mutex g_glfw_mutex;
bool g_glfw_ready = false;
std::string g_glfw_error;

std::atomic<unsigned long> g_refresh_requests{0};  // window refresh callbacks (any window)
void on_window_refresh(GLFWwindow*) { ++g_refresh_requests; }

void glfw_error(int code, const char* text) { g_glfw_error = std::string(text) + " (" + std::to_string(code) + ")"; }

// GLFW stays initialised until the process exits: closing the last X connection
// makes an X server (Xvfb included) reset, and connecting during the reset fails.
// For the same reason a failed connection is retried for a short while.
void ensure_glfw() {
  if (g_glfw_ready) return;
  glfwSetErrorCallback(glfw_error);
  for (int attempt = 0; attempt < 20; ++attempt) {
    if (glfwInit()) {
      g_glfw_ready = true;
      std::atexit(glfwTerminate);
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  throw_error("GLFW", "cannot initialise (no display? run under xvfb-run or set DISPLAY): " + g_glfw_error);
}
}  // namespace

Window::Window(int width, int height, const std::string& title, bool visible) {
  std::lock_guard<std::mutex> lock(g_glfw_mutex);
  ensure_glfw();
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
  glfwWindowHint(GLFW_DEPTH_BITS, 24);
  window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (!window_) throw_error("GLFW", "cannot open a window with an OpenGL 3.3 core context: " + g_glfw_error);
  glfwMakeContextCurrent(window_);
  glfwSetWindowRefreshCallback(window_, on_window_refresh);
  refresh_seen_ = g_refresh_requests.load();
  log_debug("GLFW window context: ", renderer(), " / ", version());
}

Window::~Window() {
  std::lock_guard<std::mutex> lock(g_glfw_mutex);
  if (window_) glfwDestroyWindow(window_);
}

void Window::make_current() { glfwMakeContextCurrent(window_); }
bool Window::should_close() const { return glfwWindowShouldClose(window_); }
void Window::request_close() { glfwSetWindowShouldClose(window_, GLFW_TRUE); }
void Window::swap_buffers() { glfwSwapBuffers(window_); }
bool Window::take_refresh_request() {
  const unsigned long n = g_refresh_requests.load();
  if (n == refresh_seen_) return false;
  refresh_seen_ = n;
  return true;
}
void Window::set_vsync(bool on) { glfwSwapInterval(on ? 1 : 0); }
void Window::framebuffer_size(int& w, int& h) const { glfwGetFramebufferSize(window_, &w, &h); }
void Window::window_size(int& w, int& h) const { glfwGetWindowSize(window_, &w, &h); }
void Window::set_icon(int width, int height, const unsigned char* rgba) {
  GLFWimage img{width, height, const_cast<unsigned char*>(rgba)};
  glfwSetWindowIcon(window_, 1, &img);
}

}  // namespace pd::render
