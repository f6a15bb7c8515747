// One background thread that runs the LATEST task only: a task posted while another waits
// replaces it (tasks are never queued), so a slider dragged faster than the work can keep up
// with is answered as fast as the work allows and never more than one task behind. A setup
// task (a model load) runs before any waiting task. The UI's live re-drape (ui/drape_worker.h)
// and live neural render (ui/neural_view.h) are built on it; they publish their results from
// inside their tasks (pd::Snapshot), so once busy() is false the last task's answer is out.
#pragma once
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>

namespace pd {

class LatestWorker {
 public:
  LatestWorker() = default;
  // Drops the waiting tasks, lets a running one finish, joins. Declare the worker after
  // everything its tasks touch, so that it is destroyed first.
  ~LatestWorker();
  LatestWorker(const LatestWorker&) = delete;
  LatestWorker& operator=(const LatestWorker&) = delete;

  // Runs `task` before any waiting posted task; replaces a setup task still waiting.
  void post_setup(std::function<void()> task);
  // Runs `task(id)` on the worker; replaces a task still waiting (counted as superseded).
  // Returns the id (ids increase from 1).
  unsigned long post(std::function<void(unsigned long id)> task);

  bool busy() const;                 // a task is waiting or running
  bool waiting() const;              // a task is waiting (another may be running)
  unsigned long completed() const;   // posted tasks run to their end (throwing ones included)
  unsigned long superseded() const;  // posted tasks replaced before they ran
  // Posted tasks finished during the last `window_s` seconds, per second.
  double per_second(double window_s = 1.0) const;
  // Mean wall time between consecutive back-to-back tasks (one waited when the previous ended):
  // the sustained rate while the requests come faster than the work; 0 before two such tasks.
  double sustained_ms() const;

 private:
  using clock = std::chrono::steady_clock;
  struct Posted {
    unsigned long id = 0;
    std::function<void(unsigned long)> run;
  };
  void ensure_thread();  // with mutex_ held
  void run();

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<std::function<void()>> setup_;
  std::optional<Posted> pending_;
  bool working_ = false, stop_ = false;
  unsigned long next_id_ = 1, completed_ = 0, superseded_ = 0;
  std::deque<clock::time_point> finished_at_;  // the last completions (bounded)
  double back_to_back_ms_sum_ = 0.0;
  long back_to_back_count_ = 0;
  clock::time_point last_finish_{};
  std::thread thread_;  // last: started after everything above exists
};

}  // namespace pd
