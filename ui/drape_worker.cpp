#include "ui/drape_worker.h"

#include <chrono>
#include <filesystem>

#include "core/drape/model_file.h"
#include "core/drape/outfit_sliders.h"
#include "core/util/error.h"
#include "core/util/log.h"

namespace pd::ui {

void DrapeWorker::load_model(const std::string& model_path, const std::string& body_path) {
  // "Loading" goes out before the worker can take the load, so its answer (published by the
  // worker) always comes after it and is never overwritten.
  DrapeModelInfo loading;
  loading.status = DrapeModelInfo::Status::Loading;
  loading.model_path = model_path;
  loading.body_path = body_path;
  model_info_.publish(std::move(loading));
  worker_.post_setup([this, model_path, body_path] {
    DrapeModelInfo info;
    info.model_path = model_path;
    info.body_path = body_path;
    std::shared_ptr<Draper> d;
    try {
      d = std::make_shared<Draper>();
      d->load(model_path, body_path);
      info.status = DrapeModelInfo::Status::Ready;
      info.code_dim = d->code_dim();
      for (int i = 0; i < d->num_training_codes(); ++i) info.training_codes.push_back(d->training_code(i));
      info.training_classes = d->training_classes();
      info.training_codes_flat = d->training_codes();
      if (!info.training_codes_flat.empty()) info.codes_fingerprint = outfit_codes_fingerprint(info.training_codes_flat);
      const bool shipped = model_path.empty() || std::filesystem::path(model_path) == default_drape_model_path();
      log_info("draping model ", shipped ? std::string("(shipped)") : model_path, ": code dimension ", info.code_dim,
               ", ", info.training_codes.size(), " training outfits");
    } catch (const std::exception& e) {
      d.reset();
      info.status = DrapeModelInfo::Status::Failed;
      info.error = e.what();
      log_warning("draping model not available: ", info.error);
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      draper_ = d;
    }
    model_info_.publish(std::move(info));  // before busy() turns false: not busy = answered
  });
}

unsigned long DrapeWorker::request(std::vector<float> code, std::vector<float> body_points,
                                   const std::array<float, 3>& global_orient) {
  return worker_.post([this, code = std::move(code), body_points = std::move(body_points), global_orient](unsigned long id) {
    const std::shared_ptr<const Draper> d = draper();
    DrapeResult r;
    r.request_id = id;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      if (!d) throw_error("draping", "no draping model loaded");
      r.points = d->drape(code, body_points, global_orient);
    } catch (const std::exception& e) {
      r.points.clear();
      r.error = e.what();
    }
    r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    results_.publish(std::move(r));
  });
}

std::shared_ptr<const Draper> DrapeWorker::draper() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return draper_;
}

bool DrapeWorker::busy() const { return worker_.busy(); }
unsigned long DrapeWorker::completed() const { return worker_.completed(); }
unsigned long DrapeWorker::superseded() const { return worker_.superseded(); }
double DrapeWorker::drapes_per_second(double window_s) const { return worker_.per_second(window_s); }
double DrapeWorker::sustained_ms() const { return worker_.sustained_ms(); }

}  // namespace pd::ui
