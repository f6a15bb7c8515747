#include "core/util/job.h"

#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <stdexcept>

#include "core/util/error.h"

namespace pd {

void JobContext::report(long step, long total, double loss, const std::string& message) {
  if (!mutex_) return;
  std::lock_guard<std::mutex> lock(*mutex_);
  progress_->step = step;
  progress_->total = total;
  progress_->fraction = total > 0 ? std::min(1.0, double(step) / double(total)) : 0.0;
  progress_->loss = loss;
  if (!message.empty()) progress_->message = message;
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  progress_->eta_s = (progress_->fraction > 1e-6) ? elapsed * (1.0 - progress_->fraction) / progress_->fraction : -1.0;
}

void JobContext::check_cancelled() const {
  if (cancelled()) throw JobCancelled();
}

JobProgress JobContext::progress() const {
  if (!mutex_) return {};
  std::lock_guard<std::mutex> lock(*mutex_);
  return *progress_;
}

Job::~Job() {
  cancel();
  if (thread_.joinable()) thread_.join();
}

void Job::start(std::string name, Work work) {
  if (running()) throw Error("job '" + name_ + "' is still running");
  if (thread_.joinable()) thread_.join();
  name_ = std::move(name);
  cancel_->store(false);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    progress_ = JobProgress{};
    progress_.loss = std::nan("");
    state_ = State::Running;
    error_.clear();
    start_ = std::chrono::steady_clock::now();
  }
  thread_ = std::thread([this, work = std::move(work)] {
    JobContext ctx;
    ctx.cancel_ = cancel_;
    ctx.mutex_ = &mutex_;
    ctx.progress_ = &progress_;
    ctx.start_ = start_;
    State final_state = State::Done;
    std::string err;
    try {
      work(ctx);
      if (cancel_->load()) final_state = State::Cancelled;
    } catch (const JobCancelled&) {
      final_state = State::Cancelled;
    } catch (const std::exception& e) {
      final_state = State::Failed;
      err = e.what();
    } catch (...) {
      final_state = State::Failed;
      err = "unknown error";
    }
    std::lock_guard<std::mutex> lock(mutex_);
    state_ = final_state;
    error_ = err;
    end_ = std::chrono::steady_clock::now();
    if (final_state == State::Done) progress_.fraction = 1.0;
  });
}

void Job::cancel() { cancel_->store(true); }

void Job::wait() {
  if (thread_.joinable()) thread_.join();
}

Job::State Job::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

JobProgress Job::progress() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return progress_;
}

std::string Job::error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return error_;
}

double Job::elapsed_s() const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto end = state_ == State::Running ? std::chrono::steady_clock::now() : end_;
  return std::chrono::duration<double>(end - start_).count();
}

namespace {
Job* g_cli_job = nullptr;
void on_sigint(int) {
  if (g_cli_job) g_cli_job->cancel();
}
std::string format_seconds(double s) {
  if (s < 0) return "--:--";
  long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}
}  // namespace

void run_with_progress_bar(const std::string& name, const Job::Work& work) {
  Job job;
  g_cli_job = &job;
  auto old = std::signal(SIGINT, on_sigint);
  job.start(name, work);
  const bool tty = ::isatty(2);
  auto last_print = std::chrono::steady_clock::now() - std::chrono::seconds(10);
  while (job.running()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    auto now = std::chrono::steady_clock::now();
    if (!tty && now - last_print < std::chrono::seconds(5)) continue;
    last_print = now;
    JobProgress p = job.progress();
    const int width = 30;
    int filled = static_cast<int>(p.fraction * width);
    std::string bar(filled, '#');
    bar += std::string(width - filled, '-');
    char loss[48] = "";
    if (!std::isnan(p.loss) && p.loss != 0.0) std::snprintf(loss, sizeof loss, " loss %.5g", p.loss);
    std::fprintf(stderr, "%s%s [%s] %5.1f%% %ld/%ld%s elapsed %s eta %s %s%s", tty ? "\r" : "", name.c_str(),
                 bar.c_str(), 100.0 * p.fraction, p.step, p.total, loss, format_seconds(job.elapsed_s()).c_str(),
                 format_seconds(p.eta_s).c_str(), p.message.c_str(), tty ? "\033[K" : "\n");
    std::fflush(stderr);
  }
  job.wait();
  std::signal(SIGINT, old);
  g_cli_job = nullptr;
  std::fprintf(stderr, "%s%s: %s in %s\033[K\n", tty ? "\r" : "", name.c_str(),
               job.state() == Job::State::Done ? "done" : job.state() == Job::State::Cancelled ? "cancelled" : "failed",
               format_seconds(job.elapsed_s()).c_str());
  if (job.state() == Job::State::Failed) throw Error(job.error());
  if (job.state() == Job::State::Cancelled) throw Error(name + ": cancelled by the user");
}

}  // namespace pd
