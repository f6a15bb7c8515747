#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <thread>
#include <numeric>

#include "core/appearance/neural_look.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/panels.h"
#include "ui/viewport.h"

namespace pd::ui {

namespace {
// Frame-time statistics of the timed frames (after `warmup`) of a GUI run.
nlohmann::json frame_stats(const GuiResult& r, int warmup) {
  std::vector<double> t(r.frame_ms.begin() + std::min<size_t>(warmup, r.frame_ms.size()), r.frame_ms.end());
  if (t.empty()) throw_error("bench", "no frames were timed");
  const double cpu_total = std::accumulate(r.cpu_ms.begin() + std::min<size_t>(warmup, r.cpu_ms.size()),
                                           r.cpu_ms.end(), 0.0);
  const double cpu_per_frame = cpu_total / t.size();
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) < 1) load[0] = -1;
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  std::vector<double> sorted = t;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  const double mean = std::accumulate(t.begin(), t.end(), 0.0) / t.size();
  const double p95 = sorted[std::min(sorted.size() - 1, static_cast<size_t>(0.95 * sorted.size()))];
  return {{"width", r.framebuffer_width},
          {"height", r.framebuffer_height},
          {"frames", t.size()},
          {"warmup_frames", warmup},
          {"body_vertices", r.body_vertices},
          {"points", r.points},
          {"median_frame_ms", median},
          {"mean_frame_ms", mean},
          {"p95_frame_ms", p95},
          {"fps_median", 1000.0 / median},
          {"fps_mean", 1000.0 / mean},
          {"cpu_ms_per_frame", cpu_per_frame},
          {"cores", cores},
          // On an idle machine the frame rate lies between these two: all CPU work serial
          // (lower) or spread perfectly over the cores (upper).
          {"idle_fps_lower_bound", 1000.0 / std::max(cpu_per_frame, 1e-3)},
          {"idle_fps_upper_bound", 1000.0 / std::max(cpu_per_frame / cores, 1e-3)},
          {"load_average_1min", load[0]},
          {"renderer", r.renderer},
          {"vsync", false}};
}
// The window of a bench: warmup + frames counted frames, vsync off, no state file.
GuiOptions bench_options(const char* name, int width, int height, int frames, int warmup) {
  if (frames < 1 || warmup < 0) throw_error(name, "frames must be >= 1 and warmup >= 0");
  GuiOptions opt;
  opt.width = width;
  opt.height = height;
  opt.frames = warmup + frames;
  opt.vsync = false;
  return opt;
}
}  // namespace

std::string bench_viewport_json(int width, int height, int frames, int warmup) {
  GuiOptions opt = bench_options("bench viewport", width, height, frames, warmup);
  opt.configure = [](AppState& s) {
    s.view.show_body = true;
    s.view.show_points = true;
    s.view.show_outfit = false;  // the body and its points only (bench outfit-panel adds the outfit)
    s.view.point_size_px = 3.0f;
    s.current_step = Step::PoseShape;
    // The camera turns every frame so the whole scene is re-rendered (no cached frame).
    s.turntable_deg_per_s = 90.0f;
  };
  const GuiResult r = run_gui(opt);
  if (!r.body_loaded) throw_error("bench viewport", "the body model did not load (see the log above)");
  nlohmann::json j = frame_stats(r, warmup);
  j["benchmark"] = "viewport";
  return j.dump(2);
}

std::string bench_outfit_panel_json(int width, int height, int frames, int warmup, bool any_body, double fps_cap) {
  GuiOptions opt = bench_options("bench outfit-panel", width, height, frames, warmup);
  opt.configure = [any_body](AppState& s) {
    s.current_step = Step::Outfit;  // its panel is drawn
    s.view.show_body = true;
    s.view.show_outfit = true;
    s.outfit.allow_other_body = any_body;
  };
  unsigned long completed0 = 0, superseded0 = 0;
  double sustained_ms = 0.0, last_ms = 0.0;
  std::string model_error;
  // Every frame moves code slider z0 (a triangle wave over [-1, 1]), as a user dragging it.
  std::chrono::steady_clock::time_point frame_start{};
  opt.on_frame = [&](AppState& s, int i) {
    // A display's refresh (vsync) paces a real window; xvfb has none, so --fps-cap paces it here.
    if (fps_cap > 0 && i > 0) std::this_thread::sleep_until(frame_start + std::chrono::duration<double>(1.0 / fps_cap));
    frame_start = std::chrono::steady_clock::now();
    if (i == warmup) completed0 = s.drape_worker.completed(), superseded0 = s.drape_worker.superseded();
    if (static_cast<int>(s.outfit.code.size()) != s.outfit.model.code_dim) return;
    std::vector<float> c = s.outfit.code;
    const float phase = std::fmod(i * 0.02f, 2.0f);
    c[0] = phase < 1.0f ? -1.0f + 2.0f * phase : 3.0f - 2.0f * phase;
    set_outfit_code(s, c);
  };
  unsigned long completed = 0, superseded = 0;
  opt.on_exit = [&](AppState& s, Viewport&) {
    completed = s.drape_worker.completed() - completed0;
    superseded = s.drape_worker.superseded() - superseded0;
    sustained_ms = s.drape_worker.sustained_ms();
    last_ms = s.outfit.last_drape_ms;
    if (s.outfit.model.status != DrapeModelInfo::Status::Ready) model_error = s.outfit.model.error;
  };
  const GuiResult r = run_gui(opt);
  if (!r.body_loaded) throw_error("bench outfit-panel", "the body model did not load (see the log above)");
  if (!model_error.empty()) throw_error("bench outfit-panel", model_error + " (--any-body skips the body check)");
  nlohmann::json j = frame_stats(r, warmup);
  double seconds = 0.0;
  for (size_t i = std::min<size_t>(warmup, r.frame_ms.size()); i < r.frame_ms.size(); ++i) seconds += r.frame_ms[i] * 1e-3;
  j["benchmark"] = "outfit-panel";
  j["drapes"] = completed;
  j["superseded_requests"] = superseded;
  j["drapes_per_s"] = seconds > 0 ? completed / seconds : 0.0;
  j["sustained_ms_per_drape"] = sustained_ms;
  j["last_drape_ms"] = last_ms;
  j["model_body_check"] = !any_body;
  j["fps_cap"] = fps_cap;
  return j.dump(2);
}

std::string bench_fit_live_json(int width, int height, double fps_cap, const std::string& outfit_config,
                                bool app_pacing, bool skip_unchanged) {
  GuiOptions opt = bench_options("bench fit-live", width, height, 100000, 0);  // ends when the fit does
  opt.app_pacing = app_pacing;
  opt.skip_unchanged = skip_unchanged;
  if (app_pacing) fps_cap = 0;
  opt.configure = [&](AppState& s) {
    s.current_step = Step::Input;
    if (!outfit_config.empty()) s.fit.outfit_config = outfit_config;
  };
  using clk = std::chrono::steady_clock;
  clk::time_point frame_start{}, first_update{}, last_update{}, fit_start{};
  std::vector<double> frame_ms;  // frames while the outfit code is being fitted
  std::vector<int> outfit_frame_index;  // their indices (GuiResult::rendered says which were drawn)
  unsigned long last_points = 0;
  long updates = 0;
  // Per phase (0 = the parallel starts, 1 = refinement): updates and first/last time shown.
  long phase_updates[2] = {0, 0};
  clk::time_point phase_first[2]{}, phase_last[2]{};
  bool started = false;
  double fit_seconds = 0.0;
  std::string error;
  opt.on_frame = [&](AppState& s, int i) {
    if (fps_cap > 0 && i > 0) std::this_thread::sleep_until(frame_start + std::chrono::duration<double>(1.0 / fps_cap));
    const clk::time_point now = clk::now();
    const bool outfit_phase = fit_running(s) && s.steps[Step::Outfit] == StepState::Running;
    if (outfit_phase && updates > 0) {
      frame_ms.push_back(std::chrono::duration<double, std::milli>(now - frame_start).count());
      outfit_frame_index.push_back(i - 1);  // the frame that just ended
    }
    frame_start = now;
    if (!started) {
      start_fit(s);
      started = true;
      fit_start = now;
      last_points = s.outfit.points_version;
      return;
    }
    if (outfit_phase && s.outfit.points_version != last_points) {
      if (updates == 0) first_update = now;
      last_update = now;
      ++updates;
      const int ph = s.fit.outfit_refining ? 1 : 0;
      if (phase_updates[ph]++ == 0) phase_first[ph] = now;
      phase_last[ph] = now;
    }
    last_points = s.outfit.points_version;
    if (!fit_running(s)) {
      fit_seconds = std::chrono::duration<double>(now - fit_start).count();
      if (s.fit.job.state() != Job::State::Done) error = s.modal_message.empty() ? "the fit did not finish" : s.modal_message;
      s.quit = true;
    }
  };
  const GuiResult r = run_gui(opt);
  if (!r.body_loaded) throw_error("bench fit-live", "the body model did not load (see the log above)");
  if (!error.empty()) throw_error("bench fit-live", error);
  if (frame_ms.empty() || updates < 2) throw_error("bench fit-live", "no outfit updates were shown while fitting");
  std::vector<double> sorted = frame_ms;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  const double p95 = sorted[std::min(sorted.size() - 1, static_cast<size_t>(0.95 * sorted.size()))];
  const double span = std::chrono::duration<double>(last_update - first_update).count();
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) < 1) load[0] = -1;
  long drawn = 0;
  for (int i : outfit_frame_index) drawn += i >= 0 && i < static_cast<int>(r.rendered.size()) && r.rendered[i];
  auto phase_rate = [&](int ph) {
    const double sp = std::chrono::duration<double>(phase_last[ph] - phase_first[ph]).count();
    return phase_updates[ph] > 1 && sp > 0 ? (phase_updates[ph] - 1) / sp : 0.0;
  };
  nlohmann::json j{{"benchmark", "fit-live"},
                   {"width", r.framebuffer_width},
                   {"height", r.framebuffer_height},
                   {"fps_cap", fps_cap},
                   {"app_pacing", app_pacing},
                   {"outfit_frames", frame_ms.size()},
                   {"outfit_median_frame_ms", median},
                   {"outfit_p95_frame_ms", p95},
                   {"outfit_fps_median", 1000.0 / median},
                   {"skip_unchanged", skip_unchanged},
                   {"outfit_frames_drawn", drawn},
                   {"outfit_drawn_fraction", frame_ms.empty() ? 0.0 : double(drawn) / frame_ms.size()},
                   {"outfit_updates", updates},
                   {"outfit_updates_per_s", span > 0 ? (updates - 1) / span : 0.0},
                   {"outfit_phase_seconds", span},
                   {"starts_phase_updates", phase_updates[0]},
                   {"starts_phase_updates_per_s", phase_rate(0)},
                   {"refine_phase_updates", phase_updates[1]},
                   {"refine_phase_updates_per_s", phase_rate(1)},
                   {"fit_seconds", fit_seconds},
                   {"load_average_1min", load[0]},
                   {"renderer", r.renderer}};
  return j.dump(2);
}

std::string bench_neural_view_json(int width, int height, int frames, int warmup, const std::string& appearance, int side,
                                   double fps_cap, bool serial) {
  GuiOptions opt = bench_options("bench neural-view", width, height, 100000, 0);  // ends after the timed frames
  std::string look = appearance;
  if (look.empty()) {
    look = state_dir() + "/bench_prior_look.pt";
    write_prior_appearance(look, 1);
  }
  opt.configure = [&](AppState& s) {
    s.current_step = Step::PoseShape;  // its sliders are drawn
    s.view.show_body = true;
    s.neural.outfit_only = true;
    s.neural.pipelined = !serial;
    if (side > 0) s.neural.resolution.min_side = s.neural.resolution.max_side = s.neural.resolution.side = side;
    open_appearance(s, look);
  };
  using clk = std::chrono::steady_clock;
  clk::time_point frame_start{}, t0{}, t1{};
  std::vector<double> frame_ms, render_ms, drape_ms, total_ms;
  std::vector<int> sides;
  std::vector<double> render_pixels;
  std::string render_size;  // the last timed render's
  unsigned long completed0 = 0, completed1 = 0, seen_version = 0;
  int timed = -1;  // frames since the first neural image
  std::string error;
  opt.on_frame = [&](AppState& s, int i) {
    if (fps_cap > 0 && i > 0) std::this_thread::sleep_until(frame_start + std::chrono::duration<double>(1.0 / fps_cap));
    const clk::time_point now = clk::now();
    NeuralView& n = s.neural;
    if (n.info.status == NeuralLookInfo::Status::Failed) error = n.info.error, s.quit = true;
    if (timed < 0 && !n.image.empty()) timed = 0;
    if (timed >= 0) {
      if (timed == warmup) completed0 = n.worker.completed(), t0 = now, seen_version = n.image_version;
      if (timed > warmup) {
        frame_ms.push_back(std::chrono::duration<double, std::milli>(now - frame_start).count());
        if (n.image_version != seen_version) {
          seen_version = n.image_version;
          render_ms.push_back(n.last_render_ms);
          drape_ms.push_back(n.last_drape_ms);
          total_ms.push_back(n.last_ms);
          sides.push_back(std::max(n.image_camera.width, n.image_camera.height));
          render_pixels.push_back(double(n.image_camera.width) * n.image_camera.height);
          render_size = std::to_string(n.image_camera.width) + "x" + std::to_string(n.image_camera.height);
        }
      }
      if (timed == warmup + frames) {
        completed1 = n.worker.completed();
        t1 = now;
        s.quit = true;
      }
      ++timed;
    }
    frame_start = now;
    if (i > 20 * 60 * 5) error = "no neural image after 5 minutes", s.quit = true;
    // The left shoulder's bend slider, a triangle wave over +-40 degrees.
    const float phase = std::fmod(i * 0.02f, 2.0f);
    const float deg = 40.0f * (phase < 1.0f ? -1.0f + 2.0f * phase : 3.0f - 2.0f * phase);
    set_joint_euler(s, 16, {0.0f, 0.0f, -45.0f + deg});
  };
  const GuiResult r = run_gui(opt);
  if (!r.body_loaded) throw_error("bench neural-view", "the body model did not load (see the log above)");
  if (!error.empty()) throw_error("bench neural-view", error);
  if (frame_ms.empty() || total_ms.empty()) throw_error("bench neural-view", "no neural renders were timed");
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::vector<double> side_d(sides.begin(), sides.end());
  const double seconds = std::chrono::duration<double>(t1 - t0).count();
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) < 1) load[0] = -1;
  nlohmann::json j{{"benchmark", "neural-view"},
                   {"width", r.framebuffer_width},
                   {"height", r.framebuffer_height},
                   {"frames", frame_ms.size()},
                   {"warmup_frames", warmup},
                   {"fps_cap", fps_cap},
                   {"median_frame_ms", median(frame_ms)},
                   {"fps_median", 1000.0 / median(frame_ms)},
                   {"neural_renders", completed1 - completed0},
                   {"neural_renders_per_s", seconds > 0 ? (completed1 - completed0) / seconds : 0.0},
                   {"render_long_side_median", median(side_d)},
                   {"render_pixels_median", median(render_pixels)},
                   {"last_render_size", render_size},
                   {"fixed_side", side},
                   {"pipelined", !serial},
                   {"median_neural_ms", median(total_ms)},
                   {"median_drape_ms", median(drape_ms)},
                   {"median_render_ms", median(render_ms)},
                   {"appearance", appearance.empty() ? "renderer prior, random descriptors" : appearance},
                   {"load_average_1min", load[0]},
                   {"renderer", r.renderer}};
  return j.dump(2);
}

}  // namespace pd::ui
