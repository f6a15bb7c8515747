#include "core/util/log.h"

#include <cstdio>
#include <mutex>

namespace pd {
namespace {
std::mutex g_mutex;
LogLevel g_level = LogLevel::Info;
std::function<void(LogLevel, const std::string&)> g_sink;
const char* level_name(LogLevel l) {
  switch (l) {
    case LogLevel::Debug: return "debug";
    case LogLevel::Info: return "info";
    case LogLevel::Warning: return "warning";
    case LogLevel::Error: return "error";
  }
  return "?";
}
}  // namespace

void set_log_level(LogLevel level) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_level = level;
}
LogLevel log_level() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_level;
}
void set_log_sink(std::function<void(LogLevel, const std::string&)> sink) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_sink = std::move(sink);
}
void log_message(LogLevel level, const std::string& text) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (level < g_level) return;
  if (g_sink) {
    g_sink(level, text);
    return;
  }
  std::fprintf(stderr, "[%s] %s\n", level_name(level), text.c_str());
}

}  // namespace pd
