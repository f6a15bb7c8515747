// The log panel's lines: a thread-safe ring of the last 1000 pd::log_* lines (jobs log from
// worker threads; the GUI's log sink adds them, the status bar and log panel read them).
#pragma once
#include <deque>
#include <mutex>
#include <string>
#include <vector>

#include "core/util/log.h"

namespace pd::ui {

struct LogLine {
  LogLevel level;
  std::string text;
};

// Thread-safe ring of log lines (jobs log from worker threads).
class LogBuffer {
 public:
  void add(LogLevel level, const std::string& text);
  std::vector<LogLine> lines() const;
  LogLine last() const;
  size_t count() const;
  void clear();

 private:
  mutable std::mutex mutex_;
  std::deque<LogLine> lines_;
  size_t total_ = 0;
};

}  // namespace pd::ui
