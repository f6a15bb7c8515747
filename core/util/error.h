// Errors thrown at I/O and validation boundaries. The message names the file
// or field and what was expected; the CLI prints it, the GUI shows a modal.
#pragma once
#include <stdexcept>
#include <string>

namespace pd {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "<where>: <what>", e.g. input_error("body.npz: key 'weights'", "expected shape (6890, 24), got (6890, 23)").
[[noreturn]] void throw_error(const std::string& where, const std::string& what);

}  // namespace pd
