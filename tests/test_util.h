// Helpers shared by tests: the message of a pd::Error, and running the built `pointdrape`
// (PD_TEST_BINARY) or a shell command with stdout and stderr captured.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <functional>
#include <string>

#include "core/util/error.h"

namespace pd_test {

// The what() of the pd::Error `f` throws; "" when it throws none.
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const pd::Error& e) {
    return e.what();
  }
  return "";
}

// Runs `command` in a shell; stdout and stderr together; *rc = its exit status (128 + signal).
inline std::string run_shell(const std::string& command, int* rc) {
  const std::string cmd = "(" + command + ") 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = pclose(p);
  *rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return out;
}

#ifdef PD_TEST_BINARY
inline std::string run_cli(const std::string& args, int* rc) { return run_shell(std::string(PD_TEST_BINARY) + " " + args, rc); }
#endif

inline bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace pd_test
