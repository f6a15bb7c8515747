#include "ui/frame_loop.h"

#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <time.h>

#include <cfloat>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include "render/gl.h"
#include "ui/app_state.h"
#include "ui/panels.h"
#include "ui/video_timeline.h"
#include "ui/viewport.h"

namespace pd::ui {
namespace {

constexpr const char* kFontPath = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

struct ImGuiGuard {
  explicit ImGuiGuard(FrameContext& context) : context_(context) {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // the layout is fixed; our own state file persists the rest
    io.ConfigFlags |= ImGuiConfigFlags_NavEnableKeyboard;
    const float xs = context.content_scale();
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
    context.init_imgui_platform();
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
    context_.shutdown_imgui_platform();
    ImGui::DestroyContext();
  }

 private:
  FrameContext& context_;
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

  if (!workflow_step(s.current_step).draw) s.current_step = Step::PoseShape;  // a step not implemented yet
  const WorkflowStep& step = workflow_step(s.current_step);
  ImGui::SetNextWindowPos(ImVec2(W - right_w, menu_h));
  ImGui::SetNextWindowSize(ImVec2(right_w, body_h));
  const std::string title = std::string(step_name(step.step)) + "###controls";
  ImGui::Begin(title.c_str(), nullptr, fixed);
  step.draw(s);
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

// The start-up actions: the dataset (--dataset, or the last one when the app starts on its
// step), the session (--session), the body (the saved one, else the default).
void start_up(AppState& s, const GuiOptions& opt) {
  if (!opt.dataset_dir.empty()) {
    s.current_step = Step::Dataset;
    open_dataset(s, opt.dataset_dir);  // an error is shown in the panel and the status line
  } else if (s.current_step == Step::Dataset && !s.dataset.folder.empty()) {
    open_dataset(s, s.dataset.folder);  // reopen the last dataset when the app starts on that step
  }
  if (!opt.session_dir.empty()) {
    guarded(s, "Opening the fit session " + opt.session_dir, [&] { open_session(s, opt.session_dir); });
  } else if (!s.last_session_dir.empty()) {
    // The session open when the app last saved its state (a relaunch after a crash included).
    std::error_code ec;
    if (std::filesystem::is_regular_file(std::filesystem::path(s.last_session_dir) / "session.json", ec))
      guarded(s, "Reopening the last fit session " + s.last_session_dir, [&] { open_session(s, s.last_session_dir); });
  }
  if (!opt.appearance.empty()) {
    s.current_step = Step::Render;
    guarded(s, "Opening the appearance " + opt.appearance, [&] { open_appearance(s, opt.appearance); });
  }
  if (!s.body_job.running() &&
      !guarded(s, "Loading the body model", [&] { request_body(s, s.body_path); }) && !s.body_path.empty())
    guarded(s, "Loading the default body", [&] { request_body(s, ""); });
}

// Frames mode counts frames once the body has loaded (or failed), the outfit drape has caught up and
// an appearance being opened has loaded (or failed) and shown its sharp neural render.
bool ready_to_count(const AppState& s) {
  const bool body_settled = !s.body_job.running() && s.body_slot.generation() == s.body_generation;
  const bool outfit_ready = !s.body || (!s.outfit.model_key.empty() && outfit_settled(s));
  const bool neural_ready = s.neural.info.status != NeuralLookInfo::Status::Loading &&
                            (!neural_active(s) || !s.body || s.neural.image_full);
  return body_settled && outfit_ready && neural_ready;
}

// Once per frame, before the UI: the steps take their workers' results.
void update_steps(AppState& s) {
  guarded(s, "Playing the pose sequence", [&] { update_sequence(s); });
  guarded(s, "Playing the video", [&] { update_video_timeline(s); });
  guarded(s, "Updating the body", [&] { update_body(s); });
  guarded(s, "Updating the fit", [&] { update_fit(s); });
  guarded(s, "Updating the export", [&] { update_export(s); });
  guarded(s, "Updating the render", [&] { update_render(s); });
  guarded(s, "Updating the appearance capture", [&] { update_appearance(s); });
  guarded(s, "Updating the photo inputs", [&] { update_photo(s); });
  guarded(s, "Updating the outfit", [&] { update_outfit(s); });
  if (s.turntable_deg_per_s > 0.0f)
    s.camera.yaw_deg = std::fmod(s.camera.yaw_deg + s.turntable_deg_per_s * std::min(s.frame_ms, 100.0f) * 1e-3f, 360.0f);
}

// Draws the frame into the context's target: one clear in the viewport's colour, the panels'
// backgrounds as scissored clears, the viewport, ImGui.
void draw_frame(FrameContext& context, AppState& s, Viewport& viewport, const Layout& layout, const ImVec4& panel_bg,
                int fbw, int fbh, const ImVec2& scale) {
  context.bind_frame_target();
  glViewport(0, 0, fbw, fbh);
  // One clear for the whole window in the viewport's colour (the panels cover the rest).
  glClearColor(s.view.background[0], s.view.background[1], s.view.background[2], 1.0f);
  glClearDepth(1.0);
  glDepthMask(GL_TRUE);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_SCISSOR_TEST);
  glClearColor(panel_bg.x, panel_bg.y, panel_bg.z, 1.0f);
  for (const Rect& p : layout.panels) {
    const int px = static_cast<int>(std::lround(p.x * scale.x)), pw = static_cast<int>(std::lround(p.w * scale.x));
    const int ph = static_cast<int>(std::lround(p.h * scale.y));
    const int py = fbh - static_cast<int>(std::lround(p.y * scale.y)) - ph;
    glScissor(px, py, std::max(pw, 0), std::max(ph, 0));
    glClear(GL_COLOR_BUFFER_BIT);
  }
  glDisable(GL_SCISSOR_TEST);
  guarded(s, "Drawing the viewport", [&] { viewport.draw(s, layout.viewport, scale.x, scale.y, fbh); });
  glViewport(0, 0, fbw, fbh);
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

}  // namespace

GuiResult run_frame_loop(FrameContext& context, AppState& s, const GuiOptions& opt) {
  GuiResult result;
  result.renderer = s.gl_renderer;
  ImGuiGuard imgui(context);
  Viewport viewport;
  // render::FrameCache blits its kept frame to framebuffer 0: without one (headless) the
  // viewport is drawn straight into the frame target.
  viewport.frame_cache().enabled = opt.frame_cache && context.draws_to_default_framebuffer();
  start_up(s, opt);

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
  while (!context.should_close() && !s.quit) {
    // Nothing animates: redraw on input, at least kIdleFps times a second. While only background
    // work runs (a fit, a drape) redraw kBackgroundFps times a second: fast enough to show every
    // result, and the CPU the UI would spend spinning goes to the work (this machine class has 2 cores).
    // A render job waits for the UI thread to draw each of its frames: no pacing while it runs.
    const bool animating = s.body_job.running() || s.turntable_deg_per_s > 0.0f || sequence_playing(s) ||
                           video_playing(s) || render_running(s);
    const bool background = fit_running(s) || appearance_running(s) || s.drape_worker.busy() || s.neural.worker.busy() ||
                            s.drape_worker.results().generation() != s.outfit.result_generation;
    bool waited = false;
    if ((opt.frames == 0 || opt.app_pacing) && !animating) {
      // Input wakes the loop at once; otherwise the next frame is due one period after the last.
      const double left = frame_wait_seconds(background, std::chrono::duration<double>(clock::now() - t_wake).count());
      if (left > 0) {
        context.wait_events(left);
        waited = true;
      } else {
        context.poll_events();
      }
    } else {
      context.poll_events();
    }
    t_wake = clock::now();
    if (!counting && opt.frames > 0) {
      const double waited = std::chrono::duration<double>(clock::now() - t_start).count();
      counting = ready_to_count(s) || waited > opt.body_timeout_s;
      if (counting) t_prev = clock::now(), cpu_prev = cpu_now_ms();
    }

    if (counting && opt.on_frame) guarded(s, "Frame hook", [&] { opt.on_frame(s, counted); });
    update_steps(s);
    ImGui_ImplOpenGL3_NewFrame();
    context.new_frame();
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
      // One undo step per finished edit: nothing is recorded while a widget is held, a drag,
      // stroke, GrabCut or fit is running.
      const bool editing = ImGui::IsAnyItemActive() || ImGui::IsMouseDown(0) || s.keypoints_edit.dragging >= 0 ||
                           s.mask_edit.stroking || s.mask_edit.box_dragging || s.mask_edit.grabcut_job.running() ||
                           fit_running(s) || sequence_playing(s) || video_playing(s);
      track_edits(s, editing);
    });
    guarded(s, "Autosaving the UI state", [&] {
      autosave_state(s, std::chrono::duration<double>(clock::now().time_since_epoch()).count());
    });
    ImGui::Render();

    int fbw = 0, fbh = 0;
    context.framebuffer_size(fbw, fbh);
    const ImVec2 scale = ImGui::GetIO().DisplayFramebufferScale;
    guarded(s, "Updating the viewport", [&] { viewport.sync(s, vr); });
    const bool last = counting && (counted + 1 >= opt.frames || s.quit);  // quit (e.g. a test hook) ends early
    const bool shot = last && (!opt.screenshot_path.empty() || opt.on_screenshot);
    // A frame that would put the same pixels on screen is not drawn: the window keeps showing
    // the last one (on a software rasteriser drawing costs ~10 ms of CPU that a fit can use).
    // Input, a running job's progress, a new outfit cloud all change what is drawn, so those
    // frames are drawn as before; the system's refresh requests and a 1 s ceiling also draw.
    const uint64_t ui_hash = imgui_frame_hash(fbw, fbh);
    const bool refresh = context.take_refresh_request();
    const double since_drawn = std::chrono::duration<double>(clock::now() - t_drawn).count();
    const bool skip = opt.skip_unchanged && drawn_once && !shot && !refresh && ui_hash == drawn_hash &&
                      since_drawn < 1.0 && viewport.unchanged(s, vr, scale.x, scale.y, fbh);
    if (!skip) {
      draw_frame(context, s, viewport, layout, imgui.panel_bg, fbw, fbh, scale);
      if (shot) {
        const render::RgbaImage image = context.read_frame();
        if (opt.on_screenshot) opt.on_screenshot(image);
        if (!opt.screenshot_path.empty()) {
          render::save_png(image, opt.screenshot_path);
          log_info("screenshot written to ", opt.screenshot_path);
        }
      }
      context.present();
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
  context.window_size(s.window_width, s.window_height);
  result.body_loaded = static_cast<bool>(s.body);
  if (s.body) result.body_vertices = s.body->num_vertices();
  result.points = static_cast<int>(s.drape_points.size() / 3);
  s.body_job.wait();
  s.fit.job.cancel();
  s.fit.job.wait();
  s.render.job.cancel();  // its frames need this loop
  s.render.job.wait();
  s.appearance.job.cancel();  // keeps its checkpoint
  s.appearance.job.wait();
  release_panel_textures();
  return result;
}

}  // namespace pd::ui
