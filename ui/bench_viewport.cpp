#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <thread>
#include <numeric>

#include "core/util/error.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"

namespace pd::ui {

std::string bench_viewport_json(int width, int height, int frames, int warmup) {
  if (frames < 1 || warmup < 0) throw_error("bench viewport", "frames must be >= 1 and warmup >= 0");
  GuiOptions opt;
  opt.width = width;
  opt.height = height;
  opt.frames = warmup + frames;
  opt.vsync = false;
  opt.configure = [](AppState& s) {
    s.view.show_body = true;
    s.view.show_points = true;
    s.view.point_size_px = 3.0f;
    s.current_step = 6;
    // The camera turns every frame so the whole scene is re-rendered (no cached frame).
    s.turntable_deg_per_s = 90.0f;
  };
  const GuiResult r = run_gui(opt);
  if (!r.body_loaded) throw_error("bench viewport", "the body model did not load (see the log above)");
  std::vector<double> t(r.frame_ms.begin() + std::min<size_t>(warmup, r.frame_ms.size()), r.frame_ms.end());
  if (t.empty()) throw_error("bench viewport", "no frames were timed");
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
  nlohmann::json j = {{"benchmark", "viewport"},
                      {"width", r.framebuffer_width},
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
  return j.dump(2);
}

}  // namespace pd::ui
