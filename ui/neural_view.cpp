// Live neural render in the viewport (see neural_view.h).
#include "ui/neural_view.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/util/error.h"
#include "core/util/hash.h"
#include "core/util/log.h"
#include "ui/app_state.h"

namespace pd::ui {

// ------------------------------------------------------------------ worker
void NeuralWorker::load(const std::string& path, const std::string& body_path) {
  NeuralLookInfo loading;  // out before the worker's answer, which never gets overwritten
  loading.status = NeuralLookInfo::Status::Loading;
  loading.path = path;
  loading.body_path = body_path;
  info_.publish(std::move(loading));
  drape_.post_setup([this, path, body_path] {
    NeuralLookInfo info;
    info.path = path;
    info.body_path = body_path;
    std::shared_ptr<NeuralLook> look;
    try {
      look = std::make_shared<NeuralLook>();
      look->load(path, body_path);
      info.status = NeuralLookInfo::Status::Ready;
      info.has_points = look->has_points();
      info.betas = look->betas();
      log_info("appearance ", path, " loaded", info.has_points ? "" : " (body descriptors only)");
    } catch (const std::exception& e) {
      look.reset();
      info.status = NeuralLookInfo::Status::Failed;
      info.error = e.what();
      log_warning("appearance not loaded: ", info.error);
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      look_ = look;
    }
    info_.publish(std::move(info));
  });
}

unsigned long NeuralWorker::request(const BodyParams& params, const Camera& camera, bool cloth, bool full) {
  using clock = std::chrono::steady_clock;
  return drape_.post([this, params, camera, cloth, full](unsigned long id) {
    const clock::time_point t0 = clock::now();
    NeuralResult r;
    r.request_id = id;
    r.camera = camera;
    r.full = full;
    const std::shared_ptr<const NeuralLook> l = look();
    NeuralLook::Posed posed;
    try {
      if (!l) throw_error("neural render", "no appearance loaded");
      posed = l->pose(params);
      r.drape_ms = posed.drape_ms;
    } catch (const std::exception& e) {
      // Through the render stage too, so that results come out in request order (an older
      // render still running cannot overwrite this error after it).
      r.error = e.what();
      render_.post([this, r](unsigned long) mutable { results_.publish(std::move(r)); });
      return;
    }
    // The render stage keeps the look it was posed by: a load meanwhile replaces look_, not it.
    render_.post([this, l, posed, cloth, t0, r](unsigned long) mutable {
      try {
        const NeuralLook::Frame f = l->render(posed, r.camera);
        r.rgba = neural_rgba(f, cloth);
        r.render_ms = f.render_ms;
      } catch (const std::exception& e) {
        r.rgba = {};
        r.error = e.what();
      }
      r.ms = std::chrono::duration<double, std::milli>(clock::now() - t0).count();
      results_.publish(std::move(r));
    });
  });
}

bool NeuralWorker::accepts() const { return !drape_.busy() && !render_.waiting(); }

std::shared_ptr<const NeuralLook> NeuralWorker::look() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return look_;
}
bool NeuralWorker::busy() const { return drape_.busy() || render_.busy(); }
unsigned long NeuralWorker::completed() const { return render_.completed(); }
unsigned long NeuralWorker::superseded() const { return drape_.superseded() + render_.superseded(); }
double NeuralWorker::renders_per_second(double window_s) const { return render_.per_second(window_s); }

// ------------------------------------------------------------------ resolution
void NeuralResolution::observe(int long_side, double render_ms) {
  if (long_side <= 0 || !(render_ms > 0)) return;
  // Cost ~ pixels: the side that would take budget_ms, approached halfway (noise in timings).
  const double ideal = long_side * std::sqrt(budget_ms / render_ms);
  const double next = 0.5 * side + 0.5 * ideal;
  side = std::clamp(int(std::lround(next / 16.0)) * 16, min_side, max_side);
}

Camera neural_camera(const Camera& view, int long_side) {
  const int lw = std::max(view.width, view.height);
  const double k = double(long_side) / std::max(1, lw);
  const int w = std::max(8, int(std::lround(view.width * k))), h = std::max(8, int(std::lround(view.height * k)));
  return view.resized(w, h);
}

// ------------------------------------------------------------------ state
void open_appearance(AppState& s, const std::string& path) {
  if (path.empty()) throw_error("appearance", "choose an appearance file (capture-appearance writes one)");
  NeuralView& n = s.neural;
  n.appearance_path = path;
  n.error.clear();
  n.image = {};
  ++n.image_version;
  n.requested_key = 0;
  n.info = NeuralLookInfo{};
  n.info.status = NeuralLookInfo::Status::Loading;  // until the worker's answer is taken
  n.info.path = path;
  n.worker.load(path, s.loaded_body_path);
}

bool neural_active(const AppState& s) {
  return s.neural.enabled && s.neural.info.status == NeuralLookInfo::Status::Ready;
}

namespace {
uint64_t view_key(const BodyParams& p, const Camera& c, bool cloth) {
  Hasher64 k;
  k.add(p.pose).add(p.betas).add(p.trans).add(c.width).add(c.height).add(c.fx).add(c.fy).add(c.cx).add(c.cy).add(c.R).add(c.t).add(cloth);
  return k.h;
}
}  // namespace

void update_neural(AppState& s, const Camera& view, double now_s) {
  NeuralView& n = s.neural;
  NeuralLookInfo info;
  if (n.worker.info().take_if_newer(n.info_generation, info)) {
    n.info = info;
    if (info.status == NeuralLookInfo::Status::Failed) {
      n.error = info.error;
      report_error(s, "Loading the appearance " + info.path, info.error);
    } else if (info.status == NeuralLookInfo::Status::Ready) {
      n.error.clear();
      if (n.use_captured_shape) {
        s.params.betas = info.betas;
        s.pose_dirty = true;
      }
    }
  }
  NeuralResult r;
  if (n.worker.results().take_if_newer(n.result_generation, r)) {
    if (!r.error.empty()) {
      if (n.error != r.error) log_warning("neural render: ", r.error);
      n.error = r.error;
    } else {
      n.error.clear();
      n.image = std::move(r.rgba);
      n.image_camera = r.camera;
      n.image_full = r.full;
      ++n.image_version;
      n.last_ms = r.ms;
      n.last_render_ms = r.render_ms;
      n.last_drape_ms = r.drape_ms;
      if (!r.full) n.resolution.observe(std::max(r.camera.width, r.camera.height), r.render_ms);
    }
  }
  n.rate = n.worker.renders_per_second(1.0);
  if (!neural_active(s) || view.width <= 0 || view.height <= 0) return;
  const uint64_t key = view_key(s.params, view, n.outfit_only);
  if (key != n.last_key) {
    n.last_key = key;
    n.changed_at_s = now_s;
  }
  const bool settled = now_s - n.changed_at_s >= n.resolution.settle_s;
  // A request waits for nothing, so the next one sees the latest view.
  if (n.pipelined ? !n.worker.accepts() : n.worker.busy()) return;
  if (key != n.requested_key) {
    const int side = settled ? std::min(std::max(view.width, view.height), n.resolution.full_max_side) : n.resolution.side;
    n.last_request = n.worker.request(s.params, neural_camera(view, side), n.outfit_only, settled);
    n.requested_key = key;
    n.requested_full = settled;
  } else if (settled && !n.requested_full) {
    const int side = std::min(std::max(view.width, view.height), n.resolution.full_max_side);
    n.last_request = n.worker.request(s.params, neural_camera(view, side), n.outfit_only, true);
    n.requested_full = true;
  }
}

std::string neural_status(const AppState& s) {
  const NeuralView& n = s.neural;
  switch (n.info.status) {
    case NeuralLookInfo::Status::None: return "no appearance loaded";
    case NeuralLookInfo::Status::Loading: return "loading " + n.info.path + " ...";
    case NeuralLookInfo::Status::Failed: return "failed: " + n.info.error;
    case NeuralLookInfo::Status::Ready: break;
  }
  if (!n.enabled) return "neural render off (points shown)";
  if (!n.error.empty()) return "error: " + n.error;
  if (n.image.empty()) return "rendering ...";
  char line[200];
  std::snprintf(line, sizeof line, "neural %.1f/s, %dx%d%s, %.0f ms (drape %.0f, render %.0f); moving: %d px", n.rate,
                n.image_camera.width, n.image_camera.height, n.image_full ? " sharp" : "", n.last_ms, n.last_drape_ms,
                n.last_render_ms, n.resolution.side);
  return line;
}

}  // namespace pd::ui
