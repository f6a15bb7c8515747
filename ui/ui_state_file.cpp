#include "ui/ui_state_file.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/io/keypoints.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/hash.h"
#include "core/util/json.h"
#include "core/util/log.h"
#include "ui/app_state.h"
#include "ui/pose.h"
#include "ui/workflow.h"

namespace pd::ui {

namespace {
using nlohmann::json;

template <class T>
void read_key(const json& j, const char* key, T& out, std::vector<std::string>& bad) {
  if (!j.contains(key)) return;
  try {
    out = j.at(key).get<T>();
  } catch (const std::exception&) {
    bad.push_back(key);
  }
}
// "current_step": a step name; files written before steps were saved by name hold the
// step's index in the list (an int).
void read_current_step(const json& j, Step& out, std::vector<std::string>& bad) {
  if (!j.contains("current_step")) return;
  const json& v = j.at("current_step");
  try {
    out = v.is_number_integer() ? step_at(v.get<int>()) : step_from_name(v.get<std::string>());
  } catch (const std::exception&) {
    bad.push_back("current_step");
  }
}
}  // namespace

std::string state_to_json(const AppState& s) {
  json j;
  j["version"] = 1;
  j["window"] = {{"width", s.window_width}, {"height", s.window_height}};
  j["body_path"] = s.body_path;
  j["pose"] = s.params.pose;
  j["betas"] = s.params.betas;
  j["trans"] = s.params.trans;
  j["preset"] = s.preset;
  j["current_step"] = step_name(s.current_step);  // by name: stable when steps are added
  j["log_open"] = s.log_open;
  const ViewOptions& v = s.view;
  j["view"] = {{"show_body", v.show_body},
               {"show_points", v.show_points},
               {"show_skeleton", v.show_skeleton},
               {"color_body_by_part", v.color_body_by_part},
               {"point_coloring", static_cast<int>(v.point_coloring)},
               {"point_size_px", v.point_size_px},
               {"background", v.background},
               {"show_outfit", v.show_outfit},
               {"image_view", v.image_view}};
  j["outfit"] = {{"code", s.outfit.code}, {"model_path", s.outfit.model_path}, {"random_seed", s.outfit.random_seed},
                {"wardrobe", s.wardrobe.folder}};
  j["dataset"] = {{"folder", s.dataset.folder},
                  {"outfit", s.dataset.outfit},
                  {"pose", s.dataset.pose},
                  {"show_garment", s.dataset.show_garment},
                  {"show_points", s.dataset.show_points}};
  j["fit"] = {{"image", s.fit.image}, {"mask", s.fit.mask}, {"keypoints", s.fit.keypoints}, {"out_dir", s.fit.out_dir}};
  j["session"] = {{"dir", s.session.dir},
                  {"show_mask", s.overlays.show_mask},
                  {"mask_alpha", s.overlays.mask_alpha},
                  {"show_keypoints", s.overlays.show_keypoints}};
  const render::OrbitCamera& c = s.camera;
  j["camera"] = {{"target", {c.target.x, c.target.y, c.target.z}},
                 {"yaw_deg", c.yaw_deg},
                 {"pitch_deg", c.pitch_deg},
                 {"distance", c.distance},
                 {"fov_y_deg", c.fov_y_deg}};
  return j.dump(2);
}

void state_from_json(AppState& s, const std::string& text) {
  json j = json::parse(text);  // throws on malformed text
  if (!j.is_object()) throw_error("UI state", "expected a JSON object");
  std::vector<std::string> bad;
  if (j.contains("window") && j["window"].is_object()) {
    read_key(j["window"], "width", s.window_width, bad);
    read_key(j["window"], "height", s.window_height, bad);
    s.window_width = std::clamp(s.window_width, 640, 8192);
    s.window_height = std::clamp(s.window_height, 480, 8192);
  }
  read_key(j, "body_path", s.body_path, bad);
  read_key(j, "pose", s.params.pose, bad);
  read_key(j, "betas", s.params.betas, bad);
  read_key(j, "trans", s.params.trans, bad);
  read_key(j, "preset", s.preset, bad);
  read_current_step(j, s.current_step, bad);
  read_key(j, "log_open", s.log_open, bad);
  for (float& b : s.params.betas)
    if (!std::isfinite(b)) b = 0.0f;
  for (float& p : s.params.pose)
    if (!std::isfinite(p)) p = 0.0f;
  if (j.contains("view") && j["view"].is_object()) {
    const json& v = j["view"];
    ViewOptions& o = s.view;
    read_key(v, "show_body", o.show_body, bad);
    read_key(v, "show_points", o.show_points, bad);
    read_key(v, "show_skeleton", o.show_skeleton, bad);
    read_key(v, "color_body_by_part", o.color_body_by_part, bad);
    int coloring = static_cast<int>(o.point_coloring);
    read_key(v, "point_coloring", coloring, bad);
    o.point_coloring = static_cast<render::PointColoring>(std::clamp(coloring, 0, 2));
    read_key(v, "point_size_px", o.point_size_px, bad);
    o.point_size_px = std::clamp(o.point_size_px, 1.0f, 32.0f);
    read_key(v, "background", o.background, bad);
    read_key(v, "show_outfit", o.show_outfit, bad);
    read_key(v, "image_view", o.image_view, bad);
  }
  if (j.contains("outfit") && j["outfit"].is_object()) {
    const json& o = j["outfit"];
    read_key(o, "code", s.outfit.code, bad);
    read_key(o, "model_path", s.outfit.model_path, bad);
    read_key(o, "random_seed", s.outfit.random_seed, bad);
    read_key(o, "wardrobe", s.wardrobe.folder, bad);
    for (float& c : s.outfit.code)
      if (!std::isfinite(c)) c = 0.0f;
  }
  if (j.contains("dataset") && j["dataset"].is_object()) {
    const json& d = j["dataset"];
    read_key(d, "folder", s.dataset.folder, bad);
    read_key(d, "outfit", s.dataset.outfit, bad);
    read_key(d, "pose", s.dataset.pose, bad);
    read_key(d, "show_garment", s.dataset.show_garment, bad);
    read_key(d, "show_points", s.dataset.show_points, bad);
    s.dataset.folder_input = s.dataset.folder;
  }
  if (j.contains("fit") && j["fit"].is_object()) {
    const json& f = j["fit"];
    read_key(f, "image", s.fit.image, bad);
    read_key(f, "mask", s.fit.mask, bad);
    read_key(f, "keypoints", s.fit.keypoints, bad);
    read_key(f, "out_dir", s.fit.out_dir, bad);
  }
  if (j.contains("session") && j["session"].is_object()) {
    const json& d = j["session"];
    read_key(d, "dir", s.last_session_dir, bad);
    read_key(d, "show_mask", s.overlays.show_mask, bad);
    read_key(d, "mask_alpha", s.overlays.mask_alpha, bad);
    read_key(d, "show_keypoints", s.overlays.show_keypoints, bad);
    s.overlays.mask_alpha = std::clamp(s.overlays.mask_alpha, 0.0f, 1.0f);
  }
  if (j.contains("camera") && j["camera"].is_object()) {
    const json& c = j["camera"];
    std::array<float, 3> target{s.camera.target.x, s.camera.target.y, s.camera.target.z};
    read_key(c, "target", target, bad);
    s.camera.target = {target[0], target[1], target[2]};
    read_key(c, "yaw_deg", s.camera.yaw_deg, bad);
    read_key(c, "pitch_deg", s.camera.pitch_deg, bad);
    read_key(c, "distance", s.camera.distance, bad);
    read_key(c, "fov_y_deg", s.camera.fov_y_deg, bad);
    s.camera.distance = std::clamp(s.camera.distance, 0.1f, 100.0f);
    s.camera.fov_y_deg = std::clamp(s.camera.fov_y_deg, 5.0f, 120.0f);
    s.frame_camera = false;
  }
  if (!bad.empty()) {
    std::string keys;
    for (const auto& k : bad) keys += (keys.empty() ? "" : ", ") + k;
    log_warning("UI state: ignored malformed keys: ", keys);
  }
  sync_euler_from_params(s);
  s.pose_dirty = true;
}

namespace {

std::filesystem::path recovery_dir(const AppState& s) {
  return std::filesystem::path(s.state_file).parent_path() / "recovery";
}

// Writes (or removes) the recovery files when the unsaved edits changed since the last time.
void autosave_edits(AppState& s) {
  const bool mask = s.mask_edit.mask_edited && !s.mask_edit.mask.empty();
  const bool kps = s.keypoints_edit.keypoints_edited && !s.keypoints_edit.people.empty();
  Hasher64 h;
  h.add(mask).add(kps).add(s.photo.frame);
  h.bytes(s.photo.source.data(), s.photo.source.size());
  if (mask) h.bytes(s.mask_edit.mask.data.data(), s.mask_edit.mask.data.size()).add(s.mask_edit.mask.width);
  if (kps)
    for (const auto& p : s.keypoints_edit.people) h.bytes(p.points.data(), sizeof(p.points));
  if (h.h == s.recovery_hash) return;
  s.recovery_hash = h.h;
  const std::filesystem::path dir = recovery_dir(s);
  std::error_code ec;
  if (!mask && !kps) {
    std::filesystem::remove(dir / "recovery.json", ec);
    return;
  }
  std::filesystem::create_directories(dir, ec);
  if (mask) save_mask((dir / "edited_mask.png").string(), s.mask_edit.mask);
  if (kps) write_openpose((dir / "edited_keypoints.json").string(), s.keypoints_edit.people);
  json j = {{"version", 1}, {"image", s.photo.source}, {"frame", s.photo.frame}, {"mask", mask},
            {"keypoints", kps}, {"person", s.keypoints_edit.person}};
  write_file_atomic((dir / "recovery.json").string(), j.dump(1) + "\n");  // last: names what is whole
}

}  // namespace

bool autosave_state(AppState& s, double now_s) {
  if (s.state_file.empty() || now_s - s.autosaved_at_s < kAutosavePeriodS) return false;
  s.autosaved_at_s = now_s;
  autosave_edits(s);
  std::string text = state_to_json(s);
  if (text == s.autosaved_json) return false;
  write_file_atomic(s.state_file, text);
  s.autosaved_json = std::move(text);
  return true;
}

bool restore_recovered_edits(AppState& s) {
  if (s.state_file.empty() || s.photo.source.empty()) return false;
  const std::filesystem::path dir = recovery_dir(s);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(dir / "recovery.json", ec)) return false;
  try {
    const json j = parse_json(read_file((dir / "recovery.json").string()), (dir / "recovery.json").string());
    if (j.value("image", std::string()) != s.photo.source || j.value("frame", 0) != s.photo.frame) return false;
    bool restored = false;
    if (j.value("mask", false)) {
      MaskOptions opt;
      opt.format = MaskFormat::Binary;
      set_mask(s, load_cloth_mask((dir / "edited_mask.png").string(), opt, s.photo.width, s.photo.height));
      s.mask_edit.mask_source.clear();
      s.mask_edit.mask_edited = true;
      restored = true;
    }
    if (j.value("keypoints", false)) {
      KeypointsEdit& k = s.keypoints_edit;
      k.people = read_openpose_people((dir / "edited_keypoints.json").string());
      k.person = std::clamp(j.value("person", 0), 0, std::max(0, static_cast<int>(k.people.size()) - 1));
      k.keypoints_source.clear();
      k.keypoints_edited = true;
      k.keypoint_undo.clear();
      show_keypoints(s);
      restored = !k.people.empty() || restored;
    }
    if (restored) log_info("restored the unsaved mask / keypoint edits of ", s.photo.source, " from the last run");
    return restored;
  } catch (const std::exception& e) {
    log_warning("could not restore the last run's unsaved edits (", e.what(), "); the imported files are used");
    return false;
  }
}

std::string default_state_file() { return (std::filesystem::path(state_dir()) / "ui_state.json").string(); }

void save_state(const AppState& s) {
  if (s.state_file.empty()) return;
  write_file_atomic(s.state_file, state_to_json(s));
}

void load_state(AppState& s) {
  if (s.state_file.empty() || !std::filesystem::exists(s.state_file)) return;
  try {
    state_from_json(s, read_file(s.state_file));
    log_debug("UI state loaded from ", s.state_file);
  } catch (const std::exception& e) {
    log_warning("UI state ", s.state_file, " is unreadable (", e.what(), "); using defaults");
  }
}

}  // namespace pd::ui
