// The fit session folder's files (see session_io.h).
#include "core/io/session_io.h"

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "core/io/ply.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace fs = std::filesystem;

namespace pd {

InputSource input_source_from(const std::string& described) {
  InputSource s;
  if (described == kEditedInApp) s.edited = true;
  else s.path = described;
  return s;
}

namespace {

// The files a session writes (any other file in the folder is the user's and is kept).
const std::vector<std::string>& session_file_names() {
  static const std::vector<std::string> names = {"session.json", kSessionPoints, "keypoints.json", "overlay.png",
                                                 kSessionEditedMask, kSessionEditedKeypoints, kSessionVideo};
  return names;
}

bool is_session_file(const std::string& name) {
  const auto& n = session_file_names();
  return std::find(n.begin(), n.end(), name) != n.end();
}

// The manifest entry of one file: {"bytes": size, "crc32": zlib CRC-32 of its bytes, 8 hex digits}.
nlohmann::json manifest_entry(const std::string& path) {
  const std::string bytes = read_file(path);
  const uLong crc = crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size()));
  char hex[16];
  std::snprintf(hex, sizeof hex, "%08lx", static_cast<unsigned long>(crc));
  return {{"bytes", bytes.size()}, {"crc32", hex}};
}

// Swaps the folders `a` and `b` (both exist) in one step where the file system can
// (renameat2 RENAME_EXCHANGE); elsewhere by two renames (a -> b's name leaves a moment without
// `b`, never a mixed folder).
void exchange_folders(const fs::path& a, const fs::path& b) {
#ifdef RENAME_EXCHANGE
  if (::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) == 0) return;
  if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP)
    throw_error(b.string(), std::string("cannot replace the session folder: ") + std::strerror(errno));
#endif
  fs::path aside = a;
  aside += ".old";
  std::error_code ec;
  fs::remove_all(aside, ec);
  fs::rename(b, aside);
  fs::rename(a, b);
  fs::rename(aside, a);
}

// `dir` absolute and normal, without a trailing separator ("s/" names the folder s).
fs::path folder_path(const std::string& dir) {
  fs::path p = fs::absolute(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}

}  // namespace

void check_session_folder_target(const std::string& dir) {
  const fs::path d = folder_path(dir);
  std::error_code ec;
  if (fs::exists(d, ec)) {
    if (!fs::is_directory(d, ec)) throw_error(dir, "is a file, expected a session folder (new, empty, or a fit session)");
    if (!fs::exists(d / "session.json", ec) && !fs::is_empty(d, ec))
      throw_error(dir, "is a folder with other files and no session.json: expected a new or empty folder, or a fit "
                       "session to replace (saving swaps the whole folder)");
  }
  // The parent must take the staging folder beside `dir`: probe it now rather than after a fit.
  const fs::path parent = d.parent_path();
  fs::create_directories(parent, ec);
  if (ec) throw_error(parent.string(), "cannot create the folder of the session: " + ec.message());
  if (::access(parent.c_str(), W_OK | X_OK) != 0)
    throw_error(parent.string(), "not writable: the session folder " + dir + " cannot be saved there");
}

void write_session_folder(const std::string& dir_in, const SessionFolder& f) {
  check_session_folder_target(dir_in);
  const fs::path dir = folder_path(dir_in);
  // Everything is written into a staging folder beside `dir`, which is then swapped in whole:
  // a save that fails or is killed partway leaves the old session as it was.
  const fs::path staging = dir.parent_path() / ("." + dir.filename().string() + ".saving" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(staging, ec);
  try {
    fs::create_directories(staging);
    const std::string st = staging.string();
    if (!f.points.empty()) write_points_ply(st + "/" + kSessionPoints, f.points, f.point_rgb);
    write_openpose(st + "/keypoints.json", {f.keypoints});
    if (!f.overlay.empty()) save_image(st + "/overlay.png", f.overlay);
    if (!f.edited_mask.data.empty()) save_mask(st + "/" + kSessionEditedMask, f.edited_mask);
    if (!f.edited_keypoints.empty()) write_openpose(st + "/" + kSessionEditedKeypoints, f.edited_keypoints);
    if (!f.video.is_null()) write_file_atomic(st + "/" + kSessionVideo, f.video.dump(1) + "\n");
    // What else the old folder holds (the user's files and folders) is kept: hard links into the
    // staging folder (copies where links fail), the old folder untouched until the swap.
    if (fs::is_directory(dir, ec))
      for (const auto& e : fs::directory_iterator(dir)) {
        const std::string name = e.path().filename().string();
        if (is_session_file(name)) continue;
        fs::copy(e.path(), staging / name,
                 fs::copy_options::recursive | fs::copy_options::copy_symlinks | fs::copy_options::create_hard_links, ec);
        if (ec) {
          fs::remove_all(staging / name, ec);
          fs::copy(e.path(), staging / name, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
        }
      }
    // session.json, written last, names every file of the session with its size and CRC.
    nlohmann::json doc = f.doc;
    doc["version"] = kSessionVersion;
    nlohmann::json files = nlohmann::json::object();
    for (const auto& name : session_file_names())
      if (name != "session.json" && fs::exists(staging / name)) files[name] = manifest_entry((staging / name).string());
    doc["files"] = files;
    write_file_atomic(st + "/session.json", doc.dump(1) + "\n");
    if (fs::exists(dir)) {
      exchange_folders(staging, dir);
      fs::remove_all(staging, ec);  // now the old session
    } else {
      fs::rename(staging, dir);
    }
  } catch (const Error&) {
    fs::remove_all(staging, ec);
    throw;
  } catch (const std::exception& e) {
    fs::remove_all(staging, ec);
    throw_error(dir.string(), std::string("cannot save the session: ") + e.what());
  }
}

SessionFolder read_session_folder(const std::string& dir) {
  const std::string path = dir + "/session.json";
  SessionFolder f;
  f.doc = parse_json(read_file(path), path);
  try {
    if (f.doc.at("format").get<std::string>() != kSessionFormat) throw_error(path, "not a fit session");
  } catch (const nlohmann::json::exception& e) {
    throw_error(path + ": format", std::string("missing or wrong type: ") + e.what());
  }
  const auto version = f.doc.find("version");
  if (version == f.doc.end() || !version->is_number_integer() ||
      (version->get<long long>() != 1 && version->get<long long>() != kSessionVersion))
    throw_error(path + ": version", "expected 1 or " + std::to_string(kSessionVersion) +
                                        " (the session formats this build reads), got " +
                                        (version == f.doc.end() ? std::string("none") : version->dump()));
  // Version 2 names every file with its size and CRC: a folder whose files are not the ones
  // this session.json was written with (a save mixed with another) is refused. Version 1
  // sessions have no manifest and are read as they are.
  if (version->get<long long>() == kSessionVersion) {
    const auto files = f.doc.find("files");
    if (files == f.doc.end() || !files->is_object()) throw_error(path + ": files", "missing (the manifest of a version 2 session)");
    for (const auto& name : session_file_names()) {
      if (name == "session.json") continue;
      const std::string fp = dir + "/" + name;
      if (!files->contains(name)) {
        if (fs::exists(fp))
          throw_error(fp, "is not a file of this session (session.json's manifest does not name it): a mixed folder");
        continue;
      }
      if (!fs::is_regular_file(fp)) throw_error(fp, "missing: session.json names it (an incomplete session folder)");
      if (manifest_entry(fp) != (*files)[name])
        throw_error(fp, "does not match session.json's manifest (size and CRC-32): the folder mixes files of two saves");
    }
  }
  // A malformed "outfit" is the field reader's error to report.
  const auto outfit = f.doc.find("outfit");
  if (outfit != f.doc.end() && outfit->is_object() && outfit->contains("points") && (*outfit)["points"].is_string()) {
    const std::string ply = (*outfit)["points"].get<std::string>();
    if (!ply.empty()) f.points = read_points_ply(dir + "/" + ply);
  }
  if (fs::exists(dir + "/keypoints.json")) {
    f.keypoints = read_openpose(dir + "/keypoints.json", 0);
    f.has_keypoints = true;
  }
  if (fs::exists(dir + "/" + kSessionVideo)) f.video = parse_json(read_file(dir + "/" + kSessionVideo), dir + "/" + kSessionVideo);
  return f;
}

}  // namespace pd
