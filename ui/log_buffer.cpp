#include "ui/log_buffer.h"

namespace pd::ui {

void LogBuffer::add(LogLevel level, const std::string& text) {
  std::lock_guard<std::mutex> lock(mutex_);
  lines_.push_back({level, text});
  ++total_;
  while (lines_.size() > 1000) lines_.pop_front();
}
std::vector<LogLine> LogBuffer::lines() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {lines_.begin(), lines_.end()};
}
LogLine LogBuffer::last() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lines_.empty() ? LogLine{LogLevel::Info, ""} : lines_.back();
}
size_t LogBuffer::count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return total_;
}
void LogBuffer::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  lines_.clear();
}

}  // namespace pd::ui
