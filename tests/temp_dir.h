// Scratch folders for tests: <tmp>/<name>_<pid>, created empty and removed with everything in
// them, so a test run leaves nothing behind in the temporary folder (ctest runs each TEST in its
// own process, hence the pid).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

// Removed at scope exit.
struct TempDir {
  std::filesystem::path dir;
  explicit TempDir(const std::string& name)
      : dir(std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

// Removed when the test process exits (for helpers that hand out a path string).
inline std::string process_temp_dir(const std::string& name) {
  static std::vector<std::unique_ptr<TempDir>> dirs;
  dirs.push_back(std::make_unique<TempDir>(name));
  return dirs.back()->dir.string();
}
