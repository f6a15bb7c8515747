#include "core/util/error.h"
#include "core/util/error_text.h"

namespace pd {

std::string without_backtrace(const std::string& message) {
  // libtorch (c10::Error::what) appends "\nException raised from <function> at <file>:<line>
  // (most recent call first):\nframe #0: ..." to its message: the frames say nothing to a user.
  const size_t at = message.find("\nException raised from ");
  return at == std::string::npos ? message : message.substr(0, at);
}

void throw_error(const std::string& where, const std::string& what) {
  throw Error(where + ": " + without_backtrace(what));
}

}  // namespace pd
