#include "core/util/error.h"

namespace pd {
void throw_error(const std::string& where, const std::string& what) {
  throw Error(where + ": " + what);
}
}  // namespace pd
