#include "core/util/latest_worker.h"

#include <exception>

#include "core/util/log.h"

namespace pd {

LatestWorker::~LatestWorker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    pending_.reset();
    setup_.reset();
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void LatestWorker::ensure_thread() {
  if (!thread_.joinable()) thread_ = std::thread([this] { run(); });
}

void LatestWorker::post_setup(std::function<void()> task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    setup_ = std::move(task);
    ensure_thread();
  }
  wake_.notify_all();
}

unsigned long LatestWorker::post(std::function<void(unsigned long)> task) {
  unsigned long id;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_) ++superseded_;
    id = next_id_++;
    pending_ = Posted{id, std::move(task)};
    ensure_thread();
  }
  wake_.notify_all();
  return id;
}

bool LatestWorker::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return working_ || pending_ || setup_;
}

bool LatestWorker::waiting() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pending_ || setup_;
}

unsigned long LatestWorker::completed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return completed_;
}

unsigned long LatestWorker::superseded() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return superseded_;
}

double LatestWorker::per_second(double window_s) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = clock::now();
  long n = 0;
  for (auto it = finished_at_.rbegin(); it != finished_at_.rend(); ++it) {
    if (std::chrono::duration<double>(now - *it).count() > window_s) break;
    ++n;
  }
  return window_s > 0 ? n / window_s : 0.0;
}

double LatestWorker::sustained_ms() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return back_to_back_count_ > 0 ? back_to_back_ms_sum_ / back_to_back_count_ : 0.0;
}

void LatestWorker::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  bool previous_ended_with_work_waiting = false;
  while (true) {
    wake_.wait(lock, [&] { return stop_ || setup_ || pending_; });
    if (stop_) return;
    working_ = true;
    if (setup_) {
      std::function<void()> task = std::move(*setup_);
      setup_.reset();
      lock.unlock();
      try {
        task();
      } catch (const std::exception& e) {
        log_warning("background task failed: ", e.what());
      }
      lock.lock();
      working_ = false;
      previous_ended_with_work_waiting = false;
      continue;
    }
    Posted p = std::move(*pending_);
    pending_.reset();
    const bool back_to_back = previous_ended_with_work_waiting;
    lock.unlock();
    try {
      p.run(p.id);
    } catch (const std::exception& e) {
      log_warning("background task failed: ", e.what());
    }
    const auto t1 = clock::now();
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

}  // namespace pd
