// Error text for people: libtorch's errors (c10::Error::what) end in a C++ backtrace
// ("\nException raised from <function> at <file>:<line> ...\nframe #0: ..."), which says nothing
// to a user. pd::throw_error drops it from the text it wraps; the CLI and the GUI drop it from
// any other error they show.
#pragma once
#include <string>

namespace pd {

std::string without_backtrace(const std::string& message);  // defined in error.cpp

}  // namespace pd
