// The fit session folder's files (see session_io.h).
#include "core/io/session_io.h"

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

void write_session_folder(const std::string& dir, const SessionFolder& f) {
  fs::create_directories(dir);
  if (!f.points.empty()) write_points_ply(dir + "/" + kSessionPoints, f.points, f.point_rgb);
  write_openpose(dir + "/keypoints.json", {f.keypoints});
  if (!f.overlay.empty()) save_image(dir + "/overlay.png", f.overlay);
  if (!f.edited_mask.data.empty()) save_mask(dir + "/" + kSessionEditedMask, f.edited_mask);
  if (!f.edited_keypoints.empty()) write_openpose(dir + "/" + kSessionEditedKeypoints, f.edited_keypoints);
  write_file_atomic(dir + "/session.json", f.doc.dump(1) + "\n");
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
  return f;
}

}  // namespace pd
