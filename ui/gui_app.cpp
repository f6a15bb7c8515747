#include "ui/gui_app.h"

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <time.h>

#include <chrono>
#include <thread>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/util/error.h"
#include "core/util/hash.h"
#include "render/context.h"
#include "render/gl.h"
#include "render/framebuffer.h"
#include "ui/app_state.h"
#include "ui/panels.h"
#include "ui/viewport.h"

namespace pd::ui {
namespace {

constexpr const char* kFontPath = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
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

struct ImGuiGuard {
  ImGuiGuard(GLFWwindow* w) {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // the layout is fixed; our own state file persists the rest
    io.ConfigFlags |= ImGuiConfigFlags_NavEnableKeyboard;
    float xs = 1.0f, ys = 1.0f;
    glfwGetWindowContentScale(w, &xs, &ys);
    const float px = 15.0f * std::max(1.0f, xs);
    if (std::filesystem::exists(kFontPath) && io.Fonts->AddFontFromFileTTF(kFontPath, px)) {
      log_debug("font: ", kFontPath);
    } else {
      io.Fonts->AddFontDefault();
      log_warning("font ", kFontPath, " not found (install fonts-dejavu-core): using ImGui's built-in font");
    }
    ImGui::StyleColorsDark();
    ImGuiStyle& st = ImGui::GetStyle();
    st.WindowRounding = 0.0f;
    st.FrameRounding = 3.0f;
    st.GrabRounding = 3.0f;
    st.WindowBorderSize = 0.0f;
    st.ScaleAllSizes(std::max(1.0f, xs));
    panel_bg = st.Colors[ImGuiCol_WindowBg];
    st.Colors[ImGuiCol_WindowBg].w = 0.0f;   // drawn by glClear per panel (see Layout)
    st.Colors[ImGuiCol_MenuBarBg] = ImVec4(0, 0, 0, 0);
    ImGui_ImplGlfw_InitForOpenGL(w, true);
    ImGui_ImplOpenGL3_Init("#version 330 core");
    // Glyphs are drawn 1:1 at pixel positions: nearest sampling looks the same and is
    // much cheaper than bilinear on llvmpipe (every ImGui fragment samples the atlas).
    ImGui_ImplOpenGL3_CreateDeviceObjects();  // also creates the font texture (NewFrame would otherwise)
    const GLuint tex = static_cast<GLuint>(reinterpret_cast<intptr_t>(io.Fonts->TexID));
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glBindTexture(GL_TEXTURE_2D, 0);
  }
  ImVec4 panel_bg;
  ~ImGuiGuard() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
};

// The fixed panels' rectangles (window coordinates). Their backgrounds are drawn by
// glClear (ImGui's WindowBg/MenuBarBg are transparent): on llvmpipe a blended
// textured quad costs ~12 ns per pixel, a scissored clear almost nothing, and the
// panels cover ~half the window.
struct Layout {
  Rect viewport;
  std::vector<Rect> panels;
};

// Lays out the fixed panels around the viewport.
Layout draw_layout(AppState& s) {
  ImGuiIO& io = ImGui::GetIO();
  const float W = io.DisplaySize.x, H = io.DisplaySize.y;
  draw_menu_bar(s);
  const float menu_h = ImGui::GetFrameHeight();
  const float status_h = ImGui::GetFrameHeight() + 6.0f + (s.log_open ? 180.0f : 0.0f);
  const float left_w = std::min(220.0f, W * 0.25f), right_w = std::min(380.0f, W * 0.35f);
  const float body_h = std::max(0.0f, H - menu_h - status_h);
  const ImGuiWindowFlags fixed = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoBringToFrontOnFocus;

  ImGui::SetNextWindowPos(ImVec2(0, menu_h));
  ImGui::SetNextWindowSize(ImVec2(left_w, body_h));
  ImGui::Begin("Workflow", nullptr, fixed);
  draw_step_list(s);
  ImGui::End();

  const auto& steps = workflow_steps();
  if (s.current_step < 0 || s.current_step >= static_cast<int>(steps.size()) || !steps[s.current_step].draw)
    s.current_step = 6;
  ImGui::SetNextWindowPos(ImVec2(W - right_w, menu_h));
  ImGui::SetNextWindowSize(ImVec2(right_w, body_h));
  const std::string title = steps[s.current_step].name + "###controls";
  ImGui::Begin(title.c_str(), nullptr, fixed);
  steps[s.current_step].draw(s);
  ImGui::Spacing();
  draw_view_panel(s);
  ImGui::End();

  draw_status_bar(s, 0, H - status_h, W, status_h);
  draw_dialogs(s);
  Layout l;
  l.viewport = Rect{left_w, menu_h, std::max(0.0f, W - left_w - right_w), body_h};
  l.panels = {Rect{0, 0, W, menu_h}, Rect{0, menu_h, left_w, body_h}, Rect{W - right_w, menu_h, right_w, body_h},
              Rect{0, H - status_h, W, status_h}};
  return l;
}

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
  AppState s;
  LogSinkGuard sink(s);
  s.state_file = opt.state_file;
  // First launch (no saved UI state, or an empty file): the Input step with the bundled sample
  // photo, mask and keypoints, ready for "Fit a photo". Later launches restore the saved step.
  std::error_code ec;
  const bool first_launch = !s.state_file.empty() && (!std::filesystem::exists(s.state_file, ec) ||
                                                      std::filesystem::file_size(s.state_file, ec) == 0);
  load_state(s);
  if (first_launch) s.current_step = step_index("Input");
  if (opt.width > 0 && opt.height > 0) {
    s.window_width = opt.width;
    s.window_height = opt.height;
  }
  if (opt.configure) opt.configure(s);

  render::Window window(s.window_width, s.window_height, "PointDrape", opt.visible);
  window.set_vsync(opt.vsync);
  s.gl_renderer = window.renderer();
  log_info("PointDrape GUI on ", s.gl_renderer, " (OpenGL ", window.version(), ")");
  GuiResult result;
  result.renderer = s.gl_renderer;
  {
    ImGuiGuard imgui(window.handle());
    Viewport viewport;
    viewport.frame_cache().enabled = opt.frame_cache;
    if (!opt.dataset_dir.empty()) {
      s.current_step = step_index("Dataset");
      open_dataset(s, opt.dataset_dir);  // an error is shown in the panel and the status line
    } else if (s.current_step == step_index("Dataset") && !s.dataset.folder.empty()) {
      open_dataset(s, s.dataset.folder);  // reopen the last dataset when the app starts on that step
    }
    if (!opt.session_dir.empty())
      guarded(s, "Opening the fit session " + opt.session_dir, [&] { open_session(s, opt.session_dir); });
    if (!s.body_job.running() &&
        !guarded(s, "Loading the body model", [&] { request_body(s, s.body_path); }) && !s.body_path.empty())
      guarded(s, "Loading the default body", [&] { request_body(s, ""); });

    using clock = std::chrono::steady_clock;
    auto cpu_now_ms = [] {
      timespec ts{};
      clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
      return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
    };
    double cpu_prev = cpu_now_ms();
    const auto t_start = clock::now();
    auto t_prev = clock::now();
    auto t_wake = clock::now();  // when the last frame began (after waiting for input)
    int counted = 0;
    bool counting = false;
    bool drawn_once = false;
    uint64_t drawn_hash = 0;
    auto t_drawn = clock::now();
    while (!window.should_close() && !s.quit) {
      // Nothing animates: redraw on input, at least kIdleFps times a second. While only background
      // work runs (a fit, a drape) redraw kBackgroundFps times a second: fast enough to show every
      // result, and the CPU the UI would spend spinning goes to the work (this machine class has 2 cores).
      const bool animating = s.body_job.running() || s.turntable_deg_per_s > 0.0f;
      const bool background = fit_running(s) || s.drape_worker.busy() ||
                              s.drape_worker.results().generation() != s.outfit.result_generation;
      bool waited = false;
      if ((opt.frames == 0 || opt.app_pacing) && !animating) {
        // Input wakes the loop at once; otherwise the next frame is due one period after the last.
        const double left = frame_wait_seconds(background, std::chrono::duration<double>(clock::now() - t_wake).count());
        if (left > 0) {
          glfwWaitEventsTimeout(left);
          waited = true;
        } else {
          glfwPollEvents();
        }
      } else {
        glfwPollEvents();
      }
      t_wake = clock::now();
      if (!counting && opt.frames > 0) {
        const double waited = std::chrono::duration<double>(clock::now() - t_start).count();
        // Frames count once the body has loaded (or failed) and the outfit drape has caught up.
        const bool body_settled = !s.body_job.running() && s.body_slot.generation() == s.body_generation;
        const bool outfit_ready = !s.body || (!s.outfit.model_key.empty() && outfit_settled(s));
        counting = (body_settled && outfit_ready) || waited > opt.body_timeout_s;
        if (counting) t_prev = clock::now(), cpu_prev = cpu_now_ms();
      }

      if (counting && opt.on_frame) guarded(s, "Frame hook", [&] { opt.on_frame(s, counted); });
      guarded(s, "Updating the body", [&] { update_body(s); });
      guarded(s, "Updating the fit", [&] { update_fit(s); });
      guarded(s, "Updating the photo inputs", [&] { update_photo(s); });
      guarded(s, "Updating the outfit", [&] { update_outfit(s); });
      if (s.turntable_deg_per_s > 0.0f)
        s.camera.yaw_deg = std::fmod(s.camera.yaw_deg + s.turntable_deg_per_s * std::min(s.frame_ms, 100.0f) * 1e-3f, 360.0f);
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      // Frames mode (screenshots, tests, benches) ignores the pointer: what is drawn must not
      // depend on where the X pointer happens to sit (hover highlights, tooltips).
      if (opt.frames > 0) ImGui::GetIO().MousePos = ImVec2(-FLT_MAX, -FLT_MAX);
      ImGui::NewFrame();
      Layout layout;
      Rect& vr = layout.viewport;
      guarded(s, "Drawing the interface", [&] {
        layout = draw_layout(s);
        handle_shortcuts(s);
        viewport.handle_input(s, vr);
      });
      ImGui::Render();

      int fbw = 0, fbh = 0;
      window.framebuffer_size(fbw, fbh);
      const ImVec2 scale = ImGui::GetIO().DisplayFramebufferScale;
      guarded(s, "Updating the viewport", [&] { viewport.sync(s, vr); });
      const bool last = counting && (counted + 1 >= opt.frames || s.quit);  // quit (e.g. a test hook) ends early
      const bool shot = last && (!opt.screenshot_path.empty() || opt.on_screenshot);
      // A frame that would put the same pixels on screen is not drawn: the window keeps showing
      // the last one (on a software rasteriser drawing costs ~10 ms of CPU that a fit can use).
      // Input, a running job's progress, a new outfit cloud all change what is drawn, so those
      // frames are drawn as before; the system's refresh requests and a 1 s ceiling also draw.
      const uint64_t ui_hash = imgui_frame_hash(fbw, fbh);
      const bool refresh = window.take_refresh_request();
      const double since_drawn = std::chrono::duration<double>(clock::now() - t_drawn).count();
      const bool skip = opt.skip_unchanged && drawn_once && !shot && !refresh && ui_hash == drawn_hash &&
                        since_drawn < 1.0 && viewport.unchanged(s, vr, scale.x, scale.y, fbh);
      if (!skip) {
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glViewport(0, 0, fbw, fbh);
        // One clear for the whole window in the viewport's colour (the panels cover the rest).
        glClearColor(s.view.background[0], s.view.background[1], s.view.background[2], 1.0f);
        glClearDepth(1.0);
        glDepthMask(GL_TRUE);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glEnable(GL_SCISSOR_TEST);
        glClearColor(imgui.panel_bg.x, imgui.panel_bg.y, imgui.panel_bg.z, 1.0f);
        for (const Rect& p : layout.panels) {
          const int px = static_cast<int>(std::lround(p.x * scale.x)), pw = static_cast<int>(std::lround(p.w * scale.x));
          const int ph = static_cast<int>(std::lround(p.h * scale.y));
          const int py = fbh - static_cast<int>(std::lround(p.y * scale.y)) - ph;
          glScissor(px, py, std::max(pw, 0), std::max(ph, 0));
          glClear(GL_COLOR_BUFFER_BIT);
        }
        glDisable(GL_SCISSOR_TEST);
        guarded(s, "Drawing the viewport", [&] { viewport.draw(s, vr, scale.x, scale.y, fbh); });
        glViewport(0, 0, fbw, fbh);
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());

        if (shot) {
          glReadBuffer(GL_BACK);
          const render::RgbaImage image = render::read_pixels(0, 0, fbw, fbh);
          if (opt.on_screenshot) opt.on_screenshot(image);
          if (!opt.screenshot_path.empty()) {
            render::save_png(image, opt.screenshot_path);
            log_info("screenshot written to ", opt.screenshot_path);
          }
        }
        window.swap_buffers();
        drawn_once = true;
        drawn_hash = ui_hash;
        t_drawn = clock::now();
      } else if (!waited) {
        // Not paced by a wait (animating, frames mode): do not spin faster than 60 frames/s.
        std::this_thread::sleep_until(t_wake + std::chrono::microseconds(16667));
      }

      const auto now = clock::now();
      const double ms = std::chrono::duration<double, std::milli>(now - t_prev).count();
      t_prev = now;
      s.frame_ms = s.frame_ms <= 0 ? static_cast<float>(ms) : 0.9f * s.frame_ms + 0.1f * static_cast<float>(ms);
      result.framebuffer_width = fbw;
      result.framebuffer_height = fbh;
      const double cpu = cpu_now_ms();
      const double cpu_ms = cpu - cpu_prev;
      cpu_prev = cpu;
      if (counting) {
        if (waited) ++result.paced_waits;
        result.rendered.push_back(skip ? 0 : 1);
        result.frame_ms.push_back(ms);
        result.cpu_ms.push_back(cpu_ms);
        if (++counted >= opt.frames) break;
      }
    }
    if (opt.on_exit) opt.on_exit(s, viewport);
    window.window_size(s.window_width, s.window_height);
    result.body_loaded = static_cast<bool>(s.body);
    if (s.body) result.body_vertices = s.body->num_vertices();
    result.points = static_cast<int>(s.drape_points.size() / 3);
    s.body_job.wait();
    s.fit.job.cancel();
    s.fit.job.wait();
  }
  try {
    save_state(s);
  } catch (const std::exception& e) {
    log_warning("could not save the UI state: ", e.what());
  }
  return result;
}

}  // namespace pd::ui
