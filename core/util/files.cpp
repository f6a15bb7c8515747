#include "core/util/files.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/util/error.h"

namespace fs = std::filesystem;

namespace pd {

void write_file_atomic(const std::string& path, const std::string& bytes) {
  fs::path target(path);
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  fs::path tmp = target;
  tmp += ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw_error(path, "cannot open for writing");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      out.close();
      fs::remove(tmp);
      throw_error(path, "write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp);
    throw_error(path, "cannot replace file: " + ec.message());
  }
}

std::string read_file(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw_error(path, "is a directory (expected a file)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_error(path, "cannot open file (missing or unreadable)");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw_error(path, "read error");
  return s.str();
}

static fs::path exe_dir() {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : p.parent_path();
}

std::string assets_root() {
  if (const char* env = std::getenv("POINTDRAPE_ASSETS"); env && *env) return env;
  fs::path beside = exe_dir() / ".." / "share" / "pointdrape" / "assets";
  if (fs::exists(beside / "body")) return fs::weakly_canonical(beside).string();
  if (fs::exists(fs::path(POINTDRAPE_INSTALL_ASSETS) / "body")) return POINTDRAPE_INSTALL_ASSETS;
  return POINTDRAPE_SOURCE_ASSETS;
}

std::string asset_path(const std::string& relative) {
  return (fs::path(assets_root()) / relative).string();
}

std::string state_dir() {
  fs::path base;
  if (const char* x = std::getenv("XDG_STATE_HOME"); x && *x) {
    base = x;
  } else if (const char* h = std::getenv("HOME"); h && *h) {
    base = fs::path(h) / ".local" / "state";
  } else {
    base = fs::temp_directory_path();
  }
  fs::path dir = base / "pointdrape";
  std::error_code ec;
  fs::create_directories(dir, ec);
  return dir.string();
}

}  // namespace pd
