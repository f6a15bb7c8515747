// One messages API for the whole program: info / warning / error with a
// verbosity level. A sink can be installed (the GUI log panel installs one).
#pragma once
#include <functional>
#include <sstream>
#include <string>

namespace pd {

enum class LogLevel { Debug = 0, Info = 1, Warning = 2, Error = 3 };

void set_log_level(LogLevel level);
LogLevel log_level();
// The sink receives every message at or above the level; nullptr restores stderr.
void set_log_sink(std::function<void(LogLevel, const std::string&)> sink);
void log_message(LogLevel level, const std::string& text);

template <class... A>
std::string cat(const A&... parts) {
  std::ostringstream s;
  (s << ... << parts);
  return s.str();
}
template <class... A> void log_debug(const A&... a) { log_message(LogLevel::Debug, cat(a...)); }
template <class... A> void log_info(const A&... a) { log_message(LogLevel::Info, cat(a...)); }
template <class... A> void log_warning(const A&... a) { log_message(LogLevel::Warning, cat(a...)); }
template <class... A> void log_error(const A&... a) { log_message(LogLevel::Error, cat(a...)); }

}  // namespace pd
