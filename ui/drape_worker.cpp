#include "ui/drape_worker.h"

#include "core/util/error.h"
#include "core/util/log.h"

namespace pd::ui {

DrapeWorker::~DrapeWorker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    pending_.reset();
    pending_load_.reset();
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void DrapeWorker::ensure_thread() {
  if (!thread_.joinable()) thread_ = std::thread([this] { run(); });
}

void DrapeWorker::load_model(const std::string& model_path, const std::string& body_path) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // "Loading" goes out before the worker can take the request, so its answer (published by
    // the worker) always comes after it and is never overwritten.
    DrapeModelInfo info;
    info.status = DrapeModelInfo::Status::Loading;
    info.model_path = model_path;
    info.body_path = body_path;
    model_info_.publish(std::move(info));
    pending_load_ = LoadRequest{model_path, body_path};
    ensure_thread();
  }
  wake_.notify_all();
}

unsigned long DrapeWorker::request(std::vector<float> code, std::vector<float> body_points,
                                   const std::array<float, 3>& global_orient) {
  unsigned long id;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_) ++superseded_;
    id = next_id_++;
    pending_ = Request{id, std::move(code), std::move(body_points), global_orient};
    ensure_thread();
  }
  wake_.notify_all();
  return id;
}

std::shared_ptr<const Draper> DrapeWorker::draper() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return draper_;
}

bool DrapeWorker::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return working_ || pending_ || pending_load_;
}

unsigned long DrapeWorker::completed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return completed_;
}

unsigned long DrapeWorker::superseded() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return superseded_;
}

double DrapeWorker::drapes_per_second(double window_s) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = clock::now();
  long n = 0;
  for (auto it = finished_at_.rbegin(); it != finished_at_.rend(); ++it) {
    if (std::chrono::duration<double>(now - *it).count() > window_s) break;
    ++n;
  }
  return window_s > 0 ? n / window_s : 0.0;
}

double DrapeWorker::sustained_ms() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return back_to_back_count_ > 0 ? back_to_back_ms_sum_ / back_to_back_count_ : 0.0;
}

void DrapeWorker::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  bool previous_ended_with_work_waiting = false;
  while (true) {
    wake_.wait(lock, [&] { return stop_ || pending_load_ || pending_; });
    if (stop_) return;
    working_ = true;
    if (pending_load_) {
      const LoadRequest load = *pending_load_;
      pending_load_.reset();
      lock.unlock();
      DrapeModelInfo info;
      info.model_path = load.model_path;
      info.body_path = load.body_path;
      std::shared_ptr<Draper> d;
      try {
        d = std::make_shared<Draper>();
        d->load(load.model_path, load.body_path);
        info.status = DrapeModelInfo::Status::Ready;
        info.code_dim = d->code_dim();
        for (int i = 0; i < d->num_training_codes(); ++i) {
          info.training_codes.push_back(d->training_code(i));
          info.training_classes.push_back(d->training_class(i));
        }
        log_info("draping model ", load.model_path.empty() ? "(shipped)" : load.model_path, ": code dimension ",
                 info.code_dim, ", ", info.training_codes.size(), " training outfits");
      } catch (const std::exception& e) {
        d.reset();
        info.status = DrapeModelInfo::Status::Failed;
        info.error = e.what();
        log_warning("draping model not available: ", info.error);
      }
      lock.lock();
      draper_ = d;
      lock.unlock();
      model_info_.publish(std::move(info));  // before busy() turns false: not busy = answered
      lock.lock();
      working_ = false;
      previous_ended_with_work_waiting = false;
      continue;
    }
    Request req = std::move(*pending_);
    pending_.reset();
    const bool back_to_back = previous_ended_with_work_waiting;
    std::shared_ptr<const Draper> d = draper_;
    lock.unlock();

    DrapeResult r;
    r.request_id = req.id;
    const auto t0 = clock::now();
    try {
      if (!d) throw_error("draping", "no draping model loaded");
      r.points = d->drape(req.code, req.body_points, req.orient);
    } catch (const std::exception& e) {
      r.points.clear();
      r.error = e.what();
    }
    const auto t1 = clock::now();
    r.ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    results_.publish(std::move(r));

    lock.lock();
    ++completed_;
    finished_at_.push_back(t1);
    while (finished_at_.size() > 512) finished_at_.pop_front();
    if (back_to_back) {
      back_to_back_ms_sum_ += std::chrono::duration<double, std::milli>(t1 - last_finish_).count();
      ++back_to_back_count_;
    }
    last_finish_ = t1;
    previous_ended_with_work_waiting = static_cast<bool>(pending_);
    working_ = false;
  }
}

}  // namespace pd::ui
