// Long work (fitting, training, data generation) runs as a Job: a worker
// thread with progress, cancellation and a snapshot published under a mutex
// with a generation counter. The UI thread polls `progress()` / the snapshot
// each frame and re-uploads only when the generation changed; the CLI drives
// the same Job with a terminal progress bar (run_with_progress_bar).
#pragma once
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace pd {

struct JobProgress {
  double fraction = 0.0;  // 0..1
  long step = 0, total = 0;
  double loss = 0.0;      // last reported loss (NaN when none)
  double eta_s = -1.0;    // seconds left; < 0 when unknown
  std::string message;
};

// Handed to the work function: report progress, check for cancellation.
class JobContext {
 public:
  void report(long step, long total, double loss = 0.0, const std::string& message = {});
  bool cancelled() const { return cancel_->load(); }
  // Throws JobCancelled when the user asked to stop (call between steps).
  void check_cancelled() const;
  JobProgress progress() const;

 private:
  friend class Job;
  std::shared_ptr<std::atomic<bool>> cancel_;
  mutable std::mutex* mutex_ = nullptr;
  JobProgress* progress_ = nullptr;
  std::chrono::steady_clock::time_point start_;
};

struct JobCancelled : std::exception {
  const char* what() const noexcept override { return "cancelled"; }
};

// A snapshot slot: the worker publishes a value, the UI takes it when newer.
template <class T>
class Snapshot {
 public:
  void publish(T value) {
    std::lock_guard<std::mutex> lock(mutex_);
    value_ = std::move(value);
    ++generation_;
  }
  // Copies the value into `out` if it is newer than `seen`; updates `seen`.
  bool take_if_newer(unsigned long& seen, T& out) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (generation_ == seen) return false;
    seen = generation_;
    out = value_;
    return true;
  }
  unsigned long generation() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return generation_;
  }

 private:
  mutable std::mutex mutex_;
  T value_{};
  unsigned long generation_ = 0;
};

class Job {
 public:
  enum class State { Idle, Running, Done, Cancelled, Failed };
  using Work = std::function<void(JobContext&)>;

  Job() = default;
  ~Job();  // cancels and joins
  Job(const Job&) = delete;
  Job& operator=(const Job&) = delete;

  // Starts `work` on a worker thread. Throws if a job is already running.
  void start(std::string name, Work work);
  void cancel();
  void wait();
  State state() const;
  bool running() const { return state() == State::Running; }
  JobProgress progress() const;
  std::string error() const;  // message of the exception that ended a failed job
  const std::string& name() const { return name_; }
  double elapsed_s() const;

 private:
  std::string name_;
  std::thread thread_;
  mutable std::mutex mutex_;
  JobProgress progress_;
  State state_ = State::Idle;
  std::string error_;
  std::shared_ptr<std::atomic<bool>> cancel_ = std::make_shared<std::atomic<bool>>(false);
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point end_;
};

// CLI: runs `work` as a Job and draws a terminal progress bar with ETA on
// stderr until it ends. Rethrows the job's error. Ctrl-C cancels the job.
void run_with_progress_bar(const std::string& name, const Job::Work& work);

}  // namespace pd
