// The message of the pd::Error a call throws ("" when it throws none): tests that check what
// an error says (the file, the field, what was expected).
#pragma once

#include <string>

#include "core/util/error.h"

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const pd::Error& e) {
    return e.what();
  }
  return "";
}
